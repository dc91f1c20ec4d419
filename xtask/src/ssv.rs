//! `cargo xtask ssv`: write the named parameter sets as SSP parameter-value
//! files, `docs/paper/paper_transients.ssv` (the text of
//! `driveline_clunk::fmu::parameter_values::ssv`; a test checks the committed file).

use driveline_clunk::fmu::parameter_values::ssv;
use driveline_clunk::model::ParameterSet;

use crate::fmu::project_root;

/// Where each non-default set's file lives, relative to the repository.
pub const FILES: [(ParameterSet, &str); 1] = [(ParameterSet::PaperTransients, "docs/paper/paper_transients.ssv")];

pub fn run(args: &[String]) -> Result<(), String> {
    if let Some(a) = args.first() {
        return Err(format!("`ssv` takes no arguments, got `{a}`"));
    }
    for (set, file) in FILES {
        let path = project_root().join(file);
        std::fs::write(&path, ssv(set)).map_err(|e| format!("writing {}: {e}", path.display()))?;
        println!("wrote {} (parameterSet = {}, {})", path.display(), set as i32, set.name());
    }
    Ok(())
}
