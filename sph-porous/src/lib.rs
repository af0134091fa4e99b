//! sph-porous
