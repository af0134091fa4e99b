//! The validation cases, one file each.

mod archimedes;
mod cantilever;
mod dam_break;
mod darcy;
mod duct;
mod hydrostatic;
mod shear_wave;

use super::Case;

/// Every case, in the order the table lists them.
pub fn all() -> Vec<Case> {
    vec![
        Case {
            name: "hydrostatic",
            summary: "water at rest in a closed tank against p = ρ g (H - y)",
            run: hydrostatic::run,
        },
        Case {
            name: "dam-break",
            summary:
                "surge front of a collapsing n² = 2 water column against Martin & Moyce (1952)",
            run: dam_break::run,
        },
        Case {
            name: "darcy",
            summary: "seepage through a fixed saturated porous block against Darcy's law in the \
                      drag law's terms (supplement Eq. 23-25)",
            run: darcy::run,
        },
        Case {
            name: "shear-wave",
            summary: "decay of a shear wave in a weightless block against the Stokes solution \
                      (the bulk viscosity, no wall)",
            run: shear_wave::run,
        },
        Case {
            name: "duct",
            summary: "laminar flow down a square duct against the exact solution (White Eq. 3-48)",
            run: duct::run,
        },
        Case {
            name: "archimedes",
            summary: "submerged fraction of a floating porous block against ρ⁰_s / ((1 - φ) ρ_w)",
            run: archimedes::run,
        },
        Case {
            name: "cantilever",
            summary: "tip deflection of a beam under its own weight against Euler-Bernoulli, \
                      its 1/E scaling, and Poisson's ratio of a standing block",
            run: cantilever::run,
        },
    ]
}
