//! Inputs are sacred: an output path that is, contains or resolves to an input is refused
//! before any work starts.

use std::path::{Path, PathBuf};

use crate::Failure;

/// Refuses `output` when it resolves (through symlinks, `..` and relative paths) to one of
/// `inputs`, or to a folder holding one of them (a folder output replaces its destination
/// whole; a file output over a folder would be refused later anyway).
///
/// Paths that do not exist yet cannot be inputs; an input that cannot be resolved is skipped.
pub(crate) fn refuse_input_as_output(output: &Path, inputs: &[PathBuf]) -> Result<(), Failure> {
    let Some(out) = resolve(output) else {
        return Ok(());
    };
    for input in inputs {
        let Ok(inp) = std::fs::canonicalize(input) else {
            continue;
        };
        if inp == out {
            return Err(Failure::input(format!(
                "{}: is the input {}; refusing to overwrite an input (choose another output)",
                output.display(),
                input.display()
            )));
        }
        if inp.starts_with(&out) {
            return Err(Failure::input(format!(
                "{}: holds the input {}; refusing to replace it (choose another output)",
                output.display(),
                input.display()
            )));
        }
    }
    Ok(())
}

/// The absolute, symlink-free path `p` names (or would name once created): `p` itself when it
/// exists, else its nearest existing ancestor resolved with the rest appended. `None` when
/// nothing of it can be resolved.
fn resolve(p: &Path) -> Option<PathBuf> {
    if let Ok(c) = std::fs::canonicalize(p) {
        return Some(c);
    }
    let abs = std::path::absolute(p).ok()?;
    let mut rest = Vec::new();
    let mut cur = abs.as_path();
    loop {
        if let Ok(c) = std::fs::canonicalize(cur) {
            let mut out = c;
            for r in rest.iter().rev() {
                out.push(r);
            }
            return Some(out);
        }
        rest.push(cur.file_name()?.to_os_string());
        cur = cur.parent()?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outputs_resolving_to_inputs_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let seq = dir.path().join("seq");
        std::fs::create_dir_all(seq.join("gt")).unwrap();
        let gt = seq.join("gt/gt.txt");
        std::fs::write(&gt, "").unwrap();
        let inputs = vec![gt.clone(), seq.clone()];
        assert!(refuse_input_as_output(&gt, &inputs).is_err());
        assert!(refuse_input_as_output(&seq.join("gt/../gt/gt.txt"), &inputs).is_err());
        assert!(refuse_input_as_output(dir.path(), &inputs).is_err());
        assert!(refuse_input_as_output(&seq.join("pred.txt"), std::slice::from_ref(&gt)).is_ok());
        assert!(refuse_input_as_output(&dir.path().join("new/dir/x"), &inputs).is_ok());
        let link = dir.path().join("link.txt");
        std::os::unix::fs::symlink(&gt, &link).unwrap();
        assert!(refuse_input_as_output(&link, &inputs).is_err());
    }
}
