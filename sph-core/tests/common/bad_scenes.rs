//! The table of malformed scene files, shared by the loader's tests with
//! every term's scene keys (`tests/tests/scene_bad_input.rs`) and the `sph`
//! binary's (`sph-cli/tests/bad_input.rs`), which include this file by path;
//! the loader's fuzz test (`sph-core/tests/fuzz_scene.rs`) starts from
//! [`VALID_SCENE`].
//!
//! Each case is a scene file's text, or a mutation of [`VALID_SCENE`], with
//! a substring of the key path the error must name and a substring of the
//! offending value (or, where there is no value, of the message) that it
//! must show. Every error must be one line starting with the file name.

#![allow(dead_code)]

use serde_json::{json, Value};

/// A small valid scene (r = 5 cm): a pool of water and a porous sponge in a
/// 1 m container, 147 fluid and 18 solid particles.
pub const VALID_SCENE: &str = r#"{
    "Description": "bad-input test scene",
    "Configuration": {
        "particleRadius": 0.05,
        "timeStepSize": 0.001,
        "cflMethod": 0,
        "stopAt": 0.01,
        "PIISPH": { "drag": 1.0, "adhesion": 10.0, "adhesionFalloff": 0.5 }
    },
    "Materials": [
        { "id": "water", "density0": 1000, "PIISPH": { "viscosity": 0.01 } },
        { "id": "sponge", "density0": 400, "PIISPH": {
            "isFluid": false, "porosity": 0.6, "youngsModulus": 1e5, "poissonsRatio": 0.3 } }
    ],
    "RigidBodies": [
        { "geometryFile": "../models/UnitBox.obj", "translation": [0, 0.5, 0],
          "scale": [1, 1, 1], "isWall": true, "mapInvert": true }
    ],
    "FluidBlocks": [
        { "id": "water", "start": [-0.4, 0.0, -0.4], "end": [0.4, 0.4, 0.4] },
        { "id": "sponge", "start": [-0.2, 0.5, -0.2], "end": [0.2, 0.8, 0.2] }
    ]
}"#;

/// What a case feeds the loader.
#[derive(Clone, Copy)]
pub enum Input {
    /// The file's whole text.
    Text(&'static str),
    /// [`VALID_SCENE`] changed by this function.
    Mutate(fn(&mut Value)),
}

/// One malformed scene.
#[derive(Clone, Copy)]
pub struct Case {
    /// Also the file's stem: the error must start with `{name}.json`.
    pub name: &'static str,
    pub input: Input,
    /// Substring of the JSON key path the error names (for syntax errors,
    /// of the position).
    pub path: &'static str,
    /// Substring of the shown value (or of the message where no value exists).
    pub value: &'static str,
}

impl Case {
    /// The scene file's text.
    pub fn text(&self) -> String {
        match self.input {
            Input::Text(t) => t.to_string(),
            Input::Mutate(f) => {
                let mut v: Value = serde_json::from_str(VALID_SCENE).expect("valid base scene");
                f(&mut v);
                serde_json::to_string_pretty(&v).expect("serialise")
            }
        }
    }

    pub fn file_name(&self) -> String {
        format!("{}.json", self.name)
    }

    /// Check one error line (from the loader or the CLI, after `error: `).
    pub fn check_line(&self, line: &str) -> Result<(), String> {
        let file = self.file_name();
        if line.contains('\n') || line.contains('\r') {
            return Err(format!("{}: not one line: {line:?}", self.name));
        }
        if !line.contains(&file) {
            return Err(format!("{}: file {file} not named in: {line}", self.name));
        }
        if !line.contains(self.path) {
            return Err(format!(
                "{}: key `{}` not named in: {line}",
                self.name, self.path
            ));
        }
        if !line.contains(self.value) {
            return Err(format!(
                "{}: value `{}` not shown in: {line}",
                self.name, self.value
            ));
        }
        Ok(())
    }
}

const fn text(
    name: &'static str,
    t: &'static str,
    path: &'static str,
    value: &'static str,
) -> Case {
    Case {
        name,
        input: Input::Text(t),
        path,
        value,
    }
}

const fn mutate(
    name: &'static str,
    f: fn(&mut Value),
    path: &'static str,
    value: &'static str,
) -> Case {
    Case {
        name,
        input: Input::Mutate(f),
        path,
        value,
    }
}

fn remove(v: &mut Value, key: &str) {
    v.as_object_mut().expect("object").remove(key);
}

/// Add a 0.5 × 0.04 × 0.5 m plate above the sponge as `RigidBodies[1]`
/// with `motion` (none if null).
fn add_plate(v: &mut Value, motion: Value) {
    let mut plate = json!({
        "geometryFile": "UnitBox.obj", "translation": [0, 0.92, 0], "scale": [0.5, 0.04, 0.5]
    });
    if !motion.is_null() {
        plate["motion"] = motion;
    }
    v["RigidBodies"]
        .as_array_mut()
        .expect("RigidBodies")
        .push(plate);
}

/// Give the sponge's block a valid helix shape (a 3-blade fusilli along x
/// inside the block) and return the shape, for a case to spoil.
fn helix_sponge(v: &mut Value) -> &mut Value {
    v["FluidBlocks"][1]["shape"] = json!({
        "type": "helix", "center": [0, 0.65, 0], "axis": [1, 0, 0], "length": 0.3,
        "radius": 0.12, "thickness": 0.1, "turns": 0.5, "blades": 3
    });
    &mut v["FluidBlocks"][1]["shape"]
}

/// Every malformed scene, from JSON syntax to physics ranges and layout.
pub fn cases() -> Vec<Case> {
    vec![
        // --- JSON syntax ---------------------------------------------------
        text(
            "syntax_trailing_comma",
            "{\n  \"Configuration\": { \"particleRadius\": 0.05, },\n}",
            "line 2, column",
            "trailing comma",
        ),
        text(
            "syntax_missing_brace",
            "{ \"Configuration\": { \"particleRadius\": 0.05 }",
            "line 1, column",
            "EOF while parsing",
        ),
        text(
            "syntax_garbage",
            "hello, world",
            "line 1, column 1",
            "expected value",
        ),
        text(
            "syntax_empty_file",
            "",
            "line 1, column 0",
            "EOF while parsing a value",
        ),
        text(
            "syntax_whitespace_only",
            " \n\t\n",
            "line 3, column 0",
            "EOF while parsing",
        ),
        text(
            "syntax_binary_junk",
            "\u{1}\u{0}\u{7f}\u{fffd}PK\u{3}\u{4}",
            "line 1, column 1",
            "expected value",
        ),
        text(
            "syntax_nan_literal",
            "{ \"Configuration\": { \"particleRadius\": NaN } }",
            "line 1, column",
            "expected value",
        ),
        text(
            "syntax_infinity_literal",
            "{ \"Configuration\": { \"timeStepSize\": Infinity } }",
            "line 1, column",
            "expected value",
        ),
        text(
            "syntax_number_overflow",
            "{ \"Configuration\": { \"particleRadius\": 1e400 } }",
            "line 1, column",
            "number out of range",
        ),
        text(
            "syntax_single_quotes",
            "{ 'Configuration': {} }",
            "line 1, column 3",
            "key must be a string",
        ),
        text("root_is_array", "[1, 2, 3]", "(root)", "= [1,2,3]"),
        text("root_is_null", "null", "(root)", "= null"),
        // --- wrong types ---------------------------------------------------
        mutate(
            "type_radius_string",
            |v| v["Configuration"]["particleRadius"] = json!("abc"),
            "Configuration.particleRadius",
            "= \"abc\"",
        ),
        mutate(
            "type_radius_numeric_string",
            |v| v["Configuration"]["particleRadius"] = json!("0.05"),
            "Configuration.particleRadius",
            "= \"0.05\"",
        ),
        mutate(
            "type_radius_array",
            |v| v["Configuration"]["particleRadius"] = json!([0.05]),
            "Configuration.particleRadius",
            "= [0.05]",
        ),
        mutate(
            "type_gravity_number",
            |v| v["Configuration"]["gravitation"] = json!(-9.81),
            "Configuration.gravitation",
            "= -9.81",
        ),
        mutate(
            "type_gravity_two_numbers",
            |v| v["Configuration"]["gravitation"] = json!([0, -9.81]),
            "Configuration.gravitation",
            "= [0,-9.81]",
        ),
        mutate(
            "type_start_four_numbers",
            |v| v["FluidBlocks"][0]["start"] = json!([0, 0, 0, 0]),
            "FluidBlocks[0].start",
            "= [0,0,0,0]",
        ),
        mutate(
            "type_start_component_string",
            |v| v["FluidBlocks"][1]["start"] = json!([0, "x", 0]),
            "FluidBlocks[1].start[1]",
            "= \"x\"",
        ),
        mutate(
            "type_is_fluid_object",
            |v| v["Materials"][1]["PIISPH"]["isFluid"] = json!({}),
            "Materials[1].PIISPH.isFluid",
            "= {}",
        ),
        mutate(
            "type_is_fluid_string",
            |v| v["Materials"][1]["PIISPH"]["isFluid"] = json!("no"),
            "Materials[1].PIISPH.isFluid",
            "= \"no\"",
        ),
        mutate(
            "type_materials_object",
            |v| v["Materials"] = json!({ "id": "water" }),
            "Materials",
            "= {\"id\":\"water\"}",
        ),
        mutate(
            "type_block_number",
            |v| v["FluidBlocks"][0] = json!(42),
            "FluidBlocks[0]",
            "= 42",
        ),
        mutate(
            "type_configuration_string",
            |v| v["Configuration"] = json!("fast"),
            "Configuration",
            "= \"fast\"",
        ),
        mutate(
            "type_cfl_method_fraction",
            |v| v["Configuration"]["cflMethod"] = json!(0.5),
            "Configuration.cflMethod",
            "= 0.5",
        ),
        mutate(
            "type_block_id_number",
            |v| v["FluidBlocks"][0]["id"] = json!(3),
            "FluidBlocks[0].id",
            "= 3",
        ),
        mutate(
            "type_description_number",
            |v| v["Description"] = json!(42),
            "Description",
            "= 42",
        ),
        // --- unknown references and missing keys ------------------------------
        mutate(
            "unknown_material_id",
            |v| v["FluidBlocks"][1]["id"] = json!("clay"),
            "FluidBlocks[1].id",
            "= \"clay\"",
        ),
        mutate(
            "unknown_material_no_materials",
            |v| remove(v, "Materials"),
            "FluidBlocks[0].id",
            "= \"water\"",
        ),
        mutate(
            "missing_block_start",
            |v| remove(&mut v["FluidBlocks"][0], "start"),
            "FluidBlocks[0].start",
            "missing",
        ),
        mutate(
            "missing_block_end",
            |v| remove(&mut v["FluidBlocks"][1], "end"),
            "FluidBlocks[1].end",
            "missing",
        ),
        mutate(
            "missing_block_id",
            |v| remove(&mut v["FluidBlocks"][0], "id"),
            "FluidBlocks[0].id",
            "missing",
        ),
        mutate(
            "missing_material_id",
            |v| remove(&mut v["Materials"][0], "id"),
            "Materials[0].id",
            "missing",
        ),
        mutate(
            "missing_geometry_file",
            |v| remove(&mut v["RigidBodies"][0], "geometryFile"),
            "RigidBodies[0].geometryFile",
            "missing",
        ),
        mutate(
            "missing_fixed_box_max",
            |v| v["Materials"][1]["PIISPH"]["fixedBoxMin"] = json!([0, 0, 0]),
            "Materials[1].PIISPH.fixedBoxMax",
            "missing",
        ),
        mutate(
            "empty_material_id",
            |v| v["Materials"][0]["id"] = json!(""),
            "Materials[0].id",
            "= \"\"",
        ),
        mutate(
            "duplicate_material_id",
            |v| v["Materials"][1]["id"] = json!("water"),
            "Materials[1].id",
            "= \"water\"",
        ),
        // --- particle radius and time step --------------------------------------
        mutate(
            "radius_zero",
            |v| v["Configuration"]["particleRadius"] = json!(0),
            "Configuration.particleRadius",
            "= 0:",
        ),
        mutate(
            "radius_negative",
            |v| v["Configuration"]["particleRadius"] = json!(-0.01),
            "Configuration.particleRadius",
            "= -0.01",
        ),
        mutate(
            "radius_nan_string",
            |v| v["Configuration"]["particleRadius"] = json!("NaN"),
            "Configuration.particleRadius",
            "= \"NaN\"",
        ),
        mutate(
            "radius_inf_string",
            |v| v["Configuration"]["particleRadius"] = json!("inf"),
            "Configuration.particleRadius",
            "= \"inf\"",
        ),
        mutate(
            "radius_underflows",
            |v| v["Configuration"]["particleRadius"] = json!(1e-300),
            "Configuration.particleRadius",
            "= 1e-300",
        ),
        mutate(
            "radius_absurdly_large",
            |v| v["Configuration"]["particleRadius"] = json!(1e300),
            "Configuration.particleRadius",
            "= 1e+300",
        ),
        mutate(
            "time_step_zero",
            |v| v["Configuration"]["timeStepSize"] = json!(0.0),
            "Configuration.timeStepSize",
            "= 0.0",
        ),
        mutate(
            "time_step_negative",
            |v| v["Configuration"]["timeStepSize"] = json!(-0.001),
            "Configuration.timeStepSize",
            "= -0.001",
        ),
        mutate(
            "time_step_infinity_string",
            |v| v["Configuration"]["timeStepSize"] = json!("-Infinity"),
            "Configuration.timeStepSize",
            "= \"-Infinity\"",
        ),
        mutate(
            "time_step_nan_string",
            |v| v["Configuration"]["timeStepSize"] = json!("nan"),
            "Configuration.timeStepSize",
            "= \"nan\"",
        ),
        mutate(
            "cfl_method_2",
            |v| v["Configuration"]["cflMethod"] = json!(2),
            "Configuration.cflMethod",
            "= 2:",
        ),
        mutate(
            "cfl_max_below_min",
            |v| {
                v["Configuration"]["cflMethod"] = json!(1);
                v["Configuration"]["cflMaxTimeStepSize"] = json!(1e-5);
            },
            "Configuration.cflMaxTimeStepSize",
            "= 0.00001",
        ),
        mutate(
            "stop_at_zero",
            |v| v["Configuration"]["stopAt"] = json!(0),
            "Configuration.stopAt",
            "= 0:",
        ),
        mutate(
            "stop_at_minus_one",
            |v| v["Configuration"]["stopAt"] = json!(-1),
            "Configuration.stopAt",
            "= -1:",
        ),
        mutate(
            "time_step_ten_seconds",
            |v| v["Configuration"]["timeStepSize"] = json!(10),
            "Configuration.timeStepSize",
            "at most 1 s",
        ),
        mutate(
            "cfl_max_a_million_seconds",
            |v| {
                v["Configuration"]["cflMethod"] = json!(1);
                v["Configuration"]["cflMaxTimeStepSize"] = json!(1e6);
            },
            "Configuration.cflMaxTimeStepSize",
            "at most 1 s",
        ),
        mutate(
            "gravity_a_million",
            |v| v["Configuration"]["gravitation"] = json!([0, -1e6, 0]),
            "Configuration.gravitation",
            "at most 1000 m/s²",
        ),
        mutate(
            "viscosity_1e100",
            |v| v["Materials"][0]["PIISPH"]["viscosity"] = json!(1e100),
            "Materials[0].PIISPH.viscosity",
            "1e100",
        ),
        mutate(
            "viscosity_operator_unknown",
            |v| v["Materials"][0]["PIISPH"]["viscosityOperator"] = json!("xsph"),
            "Materials[0].PIISPH.viscosityOperator",
            "= \"xsph\"",
        ),
        mutate(
            "viscosity_operator_number",
            |v| v["Materials"][0]["PIISPH"]["viscosityOperator"] = json!(7),
            "Materials[0].PIISPH.viscosityOperator",
            "= 7:",
        ),
        mutate(
            "density_1e300",
            |v| v["Materials"][0]["density0"] = json!(1e300),
            "Materials[0].density0",
            "1e300",
        ),
        mutate(
            "youngs_modulus_1e20",
            |v| v["Materials"][1]["PIISPH"]["youngsModulus"] = json!(1e20),
            "Materials[1].PIISPH.youngsModulus",
            "1e20",
        ),
        mutate(
            "max_iterations_2_pow_64",
            |v| v["Configuration"]["PIISPH"]["maxIterations"] = json!(18446744073709551616.0),
            "Configuration.PIISPH.maxIterations",
            "out of range",
        ),
        mutate(
            "wall_scale_1e308",
            |v| v["RigidBodies"][0]["scale"] = json!([1e308, 1, 1]),
            "RigidBodies[0]",
            "overflows",
        ),
        mutate(
            "stop_at_nan_string",
            |v| v["Configuration"]["stopAt"] = json!("NaN"),
            "Configuration.stopAt",
            "= \"NaN\"",
        ),
        mutate(
            "gravity_component_inf_string",
            |v| v["Configuration"]["gravitation"] = json!([0, "-inf", 0]),
            "Configuration.gravitation[1]",
            "= \"-inf\"",
        ),
        mutate(
            "boundary_method_3",
            |v| v["Configuration"]["boundaryHandlingMethod"] = json!(3),
            "Configuration.boundaryHandlingMethod",
            "= 3:",
        ),
        // --- solver block -------------------------------------------------
        mutate(
            "mode_unknown",
            |v| v["Configuration"]["PIISPH"]["mode"] = json!("implicit"),
            "Configuration.PIISPH.mode",
            "= \"implicit\"",
        ),
        mutate(
            "preconditioner_unknown",
            |v| v["Configuration"]["PIISPH"]["preconditioner"] = json!("multigrid"),
            "Configuration.PIISPH.preconditioner",
            "= \"multigrid\"",
        ),
        mutate(
            "mode_number",
            |v| v["Configuration"]["PIISPH"]["mode"] = json!(1),
            "Configuration.PIISPH.mode",
            "= 1:",
        ),
        mutate(
            "drag_negative",
            |v| v["Configuration"]["PIISPH"]["drag"] = json!(-1),
            "Configuration.PIISPH.drag",
            "= -1:",
        ),
        mutate(
            "adhesion_negative",
            |v| v["Configuration"]["PIISPH"]["adhesion"] = json!(-5.0),
            "Configuration.PIISPH.adhesion",
            "= -5.0",
        ),
        mutate(
            "adhesion_falloff_above_1",
            |v| v["Configuration"]["PIISPH"]["adhesionFalloff"] = json!(1.5),
            "Configuration.PIISPH.adhesionFalloff",
            "= 1.5",
        ),
        mutate(
            "adhesion_falloff_negative",
            |v| v["Configuration"]["PIISPH"]["adhesionFalloff"] = json!(-0.1),
            "Configuration.PIISPH.adhesionFalloff",
            "= -0.1",
        ),
        mutate(
            "max_iterations_zero",
            |v| v["Configuration"]["PIISPH"]["maxIterations"] = json!(0),
            "Configuration.PIISPH.maxIterations",
            "= 0:",
        ),
        mutate(
            "max_error_zero",
            |v| v["Configuration"]["PIISPH"]["maxError"] = json!(0),
            "Configuration.PIISPH.maxError",
            "= 0:",
        ),
        mutate(
            "cg_tolerance_negative",
            |v| v["Configuration"]["PIISPH"]["cgTolerance"] = json!(-1e-4),
            "Configuration.PIISPH.cgTolerance",
            "= -0.0001",
        ),
        mutate(
            "cg_max_iterations_zero",
            |v| v["Configuration"]["PIISPH"]["cgMaxIterations"] = json!(0),
            "Configuration.PIISPH.cgMaxIterations",
            "= 0:",
        ),
        // --- materials ----------------------------------------------------
        mutate(
            "porosity_one",
            |v| v["Materials"][1]["PIISPH"]["porosity"] = json!(1.0),
            "Materials[1].PIISPH.porosity",
            "= 1.0",
        ),
        mutate(
            "porosity_negative",
            |v| v["Materials"][1]["PIISPH"]["porosity"] = json!(-0.1),
            "Materials[1].PIISPH.porosity",
            "= -0.1",
        ),
        mutate(
            "porosity_two",
            |v| v["Materials"][1]["PIISPH"]["porosity"] = json!(2),
            "Materials[1].PIISPH.porosity",
            "= 2:",
        ),
        mutate(
            "poisson_half",
            |v| v["Materials"][1]["PIISPH"]["poissonsRatio"] = json!(0.5),
            "Materials[1].PIISPH.poissonsRatio",
            "= 0.5",
        ),
        mutate(
            "poisson_above_half",
            |v| v["Materials"][1]["PIISPH"]["poissonsRatio"] = json!(0.7),
            "Materials[1].PIISPH.poissonsRatio",
            "= 0.7",
        ),
        mutate(
            "poisson_minus_one",
            |v| v["Materials"][1]["PIISPH"]["poissonsRatio"] = json!(-1),
            "Materials[1].PIISPH.poissonsRatio",
            "= -1:",
        ),
        mutate(
            "poisson_below_minus_one",
            |v| v["Materials"][1]["PIISPH"]["poissonsRatio"] = json!(-2.5),
            "Materials[1].PIISPH.poissonsRatio",
            "= -2.5",
        ),
        mutate(
            "youngs_modulus_negative",
            |v| v["Materials"][1]["PIISPH"]["youngsModulus"] = json!(-1e5),
            "Materials[1].PIISPH.youngsModulus",
            "= -100000.0",
        ),
        mutate(
            "youngs_modulus_zero",
            |v| v["Materials"][1]["PIISPH"]["youngsModulus"] = json!(0),
            "Materials[1].PIISPH.youngsModulus",
            "= 0:",
        ),
        mutate(
            "youngs_modulus_nan_string",
            |v| v["Materials"][1]["PIISPH"]["youngsModulus"] = json!("nan"),
            "Materials[1].PIISPH.youngsModulus",
            "= \"nan\"",
        ),
        mutate(
            "density_zero",
            |v| v["Materials"][0]["density0"] = json!(0),
            "Materials[0].density0",
            "= 0:",
        ),
        mutate(
            "density_negative",
            |v| v["Materials"][1]["density0"] = json!(-400),
            "Materials[1].density0",
            "= -400",
        ),
        mutate(
            "viscosity_negative",
            |v| v["Materials"][0]["PIISPH"]["viscosity"] = json!(-0.01),
            "Materials[0].PIISPH.viscosity",
            "= -0.01",
        ),
        mutate(
            "dynamic_viscosity_negative",
            |v| v["Materials"][0]["PIISPH"] = json!({ "dynamicViscosity": -2 }),
            "Materials[0].PIISPH.dynamicViscosity",
            "= -2:",
        ),
        mutate(
            "both_viscosities",
            |v| v["Materials"][0]["PIISPH"]["dynamicViscosity"] = json!(20),
            "Materials[0].PIISPH.dynamicViscosity",
            "= 20:",
        ),
        mutate(
            "standard_viscosity_negative",
            |v| {
                v["Materials"][1]["viscosityMethod"] = json!(1);
                v["Materials"][1]["Standard viscosity"] = json!({ "viscosity": -0.5 });
            },
            "Materials[1].Standard viscosity.viscosity",
            "= -0.5",
        ),
        mutate(
            "viscosity_method_2",
            |v| v["Materials"][1]["viscosityMethod"] = json!(2),
            "Materials[1].viscosityMethod",
            "= 2:",
        ),
        mutate(
            "fixed_box_inverted",
            |v| {
                v["Materials"][1]["PIISPH"]["fixedBoxMin"] = json!([0, 1, 0]);
                v["Materials"][1]["PIISPH"]["fixedBoxMax"] = json!([1, 0, 1]);
            },
            "Materials[1].PIISPH.fixedBoxMax",
            "= [1, 0, 1]",
        ),
        // --- fluid blocks -------------------------------------------------
        mutate(
            "block_end_equals_start",
            |v| v["FluidBlocks"][0]["end"] = json!([0.4, 0.0, 0.4]),
            "FluidBlocks[0].end",
            "= [0.4, 0, 0.4]",
        ),
        mutate(
            "block_end_below_start",
            |v| v["FluidBlocks"][1]["end"] = json!([-0.3, 0.8, 0.2]),
            "FluidBlocks[1].end",
            "= [-0.3, 0.8, 0.2]",
        ),
        mutate(
            "block_scale_zero",
            |v| v["FluidBlocks"][0]["scale"] = json!([1, 0, 1]),
            "FluidBlocks[0].scale",
            "= [1, 0, 1]",
        ),
        mutate(
            "block_dense_mode_1",
            |v| v["FluidBlocks"][0]["denseMode"] = json!(1),
            "FluidBlocks[0].denseMode",
            "= 1:",
        ),
        mutate(
            "block_overflows",
            |v| {
                v["FluidBlocks"][0]["start"] = json!([1e300, 1e300, 1e300]);
                v["FluidBlocks"][0]["end"] = json!([2e300, 2e300, 2e300]);
                v["FluidBlocks"][0]["scale"] = json!([1e10, 1e10, 1e10]);
            },
            "FluidBlocks[0]",
            "inf",
        ),
        mutate(
            "block_outside_container",
            |v| {
                v["FluidBlocks"][0]["start"] = json!([2.0, 2.0, 2.0]);
                v["FluidBlocks"][0]["end"] = json!([2.4, 2.4, 2.4]);
            },
            "FluidBlocks[0]",
            "outside the container RigidBodies[0]",
        ),
        mutate(
            "block_through_the_floor",
            |v| v["FluidBlocks"][0]["start"] = json!([-0.4, -0.2, -0.4]),
            "FluidBlocks[0]",
            "= [-0.4, -0.2, -0.4]..[0.4, 0.4, 0.4]",
        ),
        mutate(
            "block_too_close_to_a_wall",
            |v| {
                v["FluidBlocks"][0]["start"] = json!([0.36, 0.0, -0.4]);
                v["FluidBlocks"][0]["end"] = json!([0.56, 0.4, 0.4]);
            },
            "FluidBlocks[0]",
            "closer than r",
        ),
        mutate(
            "block_inside_an_obstacle",
            |v| {
                v["RigidBodies"].as_array_mut().unwrap().push(json!({
                    "geometryFile": "UnitBox.obj", "translation": [0, 0.65, 0],
                    "scale": [0.4, 0.4, 0.4]
                }))
            },
            "FluidBlocks[1]",
            "inside RigidBodies[1]",
        ),
        mutate(
            "no_fluid_blocks",
            |v| remove(v, "FluidBlocks"),
            "FluidBlocks",
            "no fluid or solid particles",
        ),
        mutate(
            "empty_fluid_blocks",
            |v| v["FluidBlocks"] = json!([]),
            "FluidBlocks",
            "no fluid or solid particles",
        ),
        mutate(
            "blocks_thinner_than_a_particle",
            |v| {
                v["FluidBlocks"] =
                    json!([{ "id": "water", "start": [0, 0.1, 0], "end": [0.1, 0.2, 0.1] }])
            },
            "FluidBlocks",
            "at particle radius 0.05",
        ),
        mutate(
            "block_absurdly_large",
            |v| {
                v["FluidBlocks"][0]["start"] = json!([-1e4, -1e4, -1e4]);
                v["FluidBlocks"][0]["end"] = json!([1e4, 1e4, 1e4]);
            },
            "FluidBlocks[0]",
            "GB at ~1 KB per particle",
        ),
        // --- block shapes (a helix cut from the sponge's block) ----------------
        mutate(
            "shape_type_unknown",
            |v| helix_sponge(v)["type"] = json!("torus"),
            "FluidBlocks[1].shape.type",
            "= \"torus\"",
        ),
        mutate(
            "shape_not_an_object",
            |v| v["FluidBlocks"][1]["shape"] = json!(5),
            "FluidBlocks[1].shape",
            "= 5",
        ),
        mutate(
            "shape_axis_zero",
            |v| helix_sponge(v)["axis"] = json!([0, 0, 0]),
            "FluidBlocks[1].shape.axis",
            "= [0, 0, 0]",
        ),
        mutate(
            "shape_axis_two_numbers",
            |v| helix_sponge(v)["axis"] = json!([1, 0]),
            "FluidBlocks[1].shape.axis",
            "= [1,0]",
        ),
        mutate(
            "shape_length_negative",
            |v| helix_sponge(v)["length"] = json!(-0.4),
            "FluidBlocks[1].shape.length",
            "= -0.4",
        ),
        mutate(
            "shape_radius_missing",
            |v| remove(helix_sponge(v), "radius"),
            "FluidBlocks[1].shape.radius",
            "missing",
        ),
        mutate(
            "shape_thickness_merges_the_blades",
            |v| helix_sponge(v)["thickness"] = json!(0.25),
            "FluidBlocks[1].shape.thickness",
            "= 0.25",
        ),
        mutate(
            "shape_one_blade",
            |v| helix_sponge(v)["blades"] = json!(1),
            "FluidBlocks[1].shape.blades",
            "= 1:",
        ),
        mutate(
            "shape_turns_string",
            |v| helix_sponge(v)["turns"] = json!("two"),
            "FluidBlocks[1].shape.turns",
            "= \"two\"",
        ),
        mutate(
            "shape_keep_unknown",
            |v| helix_sponge(v)["keep"] = json!("both"),
            "FluidBlocks[1].shape.keep",
            "= \"both\"",
        ),
        mutate(
            "shape_block_scaled",
            |v| {
                helix_sponge(v);
                v["FluidBlocks"][1]["scale"] = json!([2, 2, 2]);
            },
            "FluidBlocks[1].scale",
            "= [2, 2, 2]",
        ),
        mutate(
            "shape_absurdly_large",
            |v| {
                let s = helix_sponge(v);
                s["length"] = json!(1e4);
                s["radius"] = json!(1e3);
                s["thickness"] = json!(1e2);
                v["FluidBlocks"][1]["start"] = json!([-1e4, -1e4, -1e4]);
                v["FluidBlocks"][1]["end"] = json!([1e4, 1e4, 1e4]);
            },
            "FluidBlocks[1]",
            "GB at ~1 KB per particle",
        ),
        mutate(
            "shape_outside_the_container",
            |v| {
                helix_sponge(v)["center"] = json!([0, 1.5, 0]);
                v["FluidBlocks"][1]["end"] = json!([0.2, 2.0, 0.2]);
            },
            "FluidBlocks[1]",
            "outside the container RigidBodies[0]",
        ),
        // --- rigid bodies and unsupported features --------------------------
        mutate(
            "body_absurdly_large",
            |v| v["RigidBodies"][0]["scale"] = json!([1e5, 1e5, 1e5]),
            "RigidBodies[0]",
            "boundary would need",
        ),
        mutate(
            "body_thin_and_absurdly_long",
            |v| {
                v["RigidBodies"].as_array_mut().unwrap().push(json!({
                    "geometryFile": "UnitBox.obj", "translation": [0, 5, 0],
                    "scale": [1e9, 1e-9, 1e-9]
                }))
            },
            "RigidBodies[1]",
            "boundary would need",
        ),
        mutate(
            "body_scale_zero",
            |v| v["RigidBodies"][0]["scale"] = json!([1, 1, 0]),
            "RigidBodies[0].scale",
            "= [1, 1, 0]",
        ),
        mutate(
            "body_rotated",
            |v| v["RigidBodies"][0]["rotationAngle"] = json!(0.3),
            "RigidBodies[0].rotationAngle",
            "= 0.3",
        ),
        mutate(
            "body_dynamic",
            |v| v["RigidBodies"][0]["isDynamic"] = json!(true),
            "RigidBodies[0].isDynamic",
            "= true",
        ),
        mutate(
            "body_unknown_geometry_file",
            |v| v["RigidBodies"][0]["geometryFile"] = json!("../models/bunny.obj"),
            "RigidBodies[0].geometryFile",
            "= \"../models/bunny.obj\"",
        ),
        mutate(
            "body_is_wall_string",
            |v| v["RigidBodies"][0]["isWall"] = json!("yes"),
            "RigidBodies[0].isWall",
            "= \"yes\"",
        ),
        // --- kinematic bodies (`motion`) and rotated obstacles -------------
        mutate(
            "body_container_moves",
            |v| {
                v["RigidBodies"][0]["motion"] =
                    json!({ "type": "translate", "velocity": [0, 1, 0] })
            },
            "RigidBodies[0].motion",
            "translate",
        ),
        mutate(
            "motion_not_an_object",
            |v| add_plate(v, json!(5)),
            "RigidBodies[1].motion",
            "= 5",
        ),
        mutate(
            "motion_type_missing",
            |v| add_plate(v, json!({ "velocity": [0, -1, 0] })),
            "RigidBodies[1].motion.type",
            "missing",
        ),
        mutate(
            "motion_type_unknown",
            |v| add_plate(v, json!({ "type": "spin" })),
            "RigidBodies[1].motion.type",
            "= \"spin\"",
        ),
        mutate(
            "motion_velocity_missing",
            |v| add_plate(v, json!({ "type": "translate" })),
            "RigidBodies[1].motion.velocity",
            "missing",
        ),
        mutate(
            "motion_velocity_two_numbers",
            |v| add_plate(v, json!({ "type": "translate", "velocity": [0, -1] })),
            "RigidBodies[1].motion.velocity",
            "[0,-1]",
        ),
        mutate(
            "motion_start_negative",
            |v| {
                add_plate(
                    v,
                    json!({ "type": "translate", "velocity": [0, -1, 0], "start": -0.5 }),
                )
            },
            "RigidBodies[1].motion.start",
            "= -0.5",
        ),
        mutate(
            "motion_end_before_start",
            |v| {
                add_plate(
                    v,
                    json!({ "type": "translate", "velocity": [0, -1, 0], "start": 1, "end": 0.5 }),
                )
            },
            "RigidBodies[1].motion.end",
            "= 0.5",
        ),
        mutate(
            "motion_segments_overlap",
            |v| {
                add_plate(
                    v,
                    json!([
                        { "type": "translate", "velocity": [0, -1, 0], "start": 0, "end": 1 },
                        { "type": "translate", "velocity": [0, 1, 0], "start": 0.8, "end": 2 }
                    ]),
                )
            },
            "RigidBodies[1].motion[1].start",
            "= 0.8",
        ),
        mutate(
            "motion_rotate_zero_axis",
            |v| {
                add_plate(
                    v,
                    json!({ "type": "rotate", "axis": [0, 0, 0], "center": [0, 0.9, 0],
                            "angularVelocity": 1 }),
                )
            },
            "RigidBodies[1].motion.axis",
            "= [0, 0, 0]",
        ),
        mutate(
            "motion_rotate_center_missing",
            |v| {
                add_plate(
                    v,
                    json!({ "type": "rotate", "axis": [0, 1, 0], "angularVelocity": 1 }),
                )
            },
            "RigidBodies[1].motion.center",
            "missing",
        ),
        mutate(
            "motion_rotate_rate_infinite",
            |v| {
                add_plate(
                    v,
                    json!({ "type": "rotate", "axis": [0, 1, 0], "center": [0, 0.9, 0],
                            "angularVelocity": "inf" }),
                )
            },
            "RigidBodies[1].motion.angularVelocity",
            "\"inf\"",
        ),
        mutate(
            "body_rotation_axis_zero",
            |v| {
                add_plate(v, Value::Null);
                v["RigidBodies"][1]["rotationAngle"] = json!(0.4);
                v["RigidBodies"][1]["rotationAxis"] = json!([0, 0, 0]);
            },
            "RigidBodies[1].rotationAxis",
            "= [0, 0, 0]",
        ),
        mutate(
            "emitters_block",
            |v| v["Emitters"] = json!([{ "width": 5 }]),
            "Emitters",
            "not support",
        ),
    ]
}
