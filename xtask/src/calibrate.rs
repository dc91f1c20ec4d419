//! `cargo xtask calibrate`: placeholder until the calibration lands.

pub fn run(_args: &[String]) -> Result<(), String> {
    Err("calibration not implemented yet".into())
}
