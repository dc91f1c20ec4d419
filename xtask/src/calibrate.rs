//! `cargo xtask calibrate`: fit the default inertias and stiffnesses to the
//! paper's Table 1, print the result ready to paste into `Params::default`,
//! and Table 1 recomputed from the 7-DOF and 19-DOF models.

use driveline_clunk::linear::calibration::calibrate;
use driveline_clunk::linear::dof19::{GearboxDetail, table1};
use driveline_clunk::model::params::Params;

pub fn run(args: &[String]) -> Result<(), String> {
    if let Some(a) = args.first() {
        return Err(format!("`calibrate` takes no arguments, got `{a}`"));
    }
    let cal = calibrate(&Params::default());
    println!("Calibration of the 7-DOF linear model from the current defaults\n");
    println!("{cal}");
    println!("// Paste into `impl Default for Params` (src/model/params.rs):");
    for line in cal.rust_lines().lines() {
        println!("{line}");
    }
    println!();
    print!("{}", table1(&cal.params, &GearboxDetail::default()));
    Ok(())
}
