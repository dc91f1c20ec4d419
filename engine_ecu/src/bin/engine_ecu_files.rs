//! Writes EngineEcu's `modelDescription.xml`, its FMI 3.0 edition's
//! `fmi3/modelDescription.xml` and `documentation/index.html` into the
//! directory given (`cargo xtask fmu` packages them).

fn main() -> std::io::Result<()> {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).expect("usage: engine_ecu_files DIR"));
    std::fs::create_dir_all(dir.join("documentation"))?;
    std::fs::create_dir_all(dir.join("fmi3"))?;
    std::fs::write(dir.join("modelDescription.xml"), engine_ecu::fmu::model_description_xml())?;
    std::fs::write(dir.join("fmi3/modelDescription.xml"), engine_ecu::fmu::model_description_fmi3_xml())?;
    std::fs::write(dir.join("documentation/index.html"), engine_ecu::fmu::documentation_html())
}
