//! The FMU archive: `modelDescription.xml`, the shared object under `binaries/linux64/`, and the
//! model under `resources/`.

use std::io::Write;
use std::path::Path;

use kirchhoff_netlist::Netlist;
use zip::write::SimpleFileOptions;

use crate::description::{guid, model_description, Header, Kinds};
use crate::instance::MODEL_FILE;
use crate::structure::dependencies;
use crate::variables::Variables;

/// What an export wrote.
#[derive(Clone, Debug)]
pub struct Exported {
    /// The model identifier (the shared object's name).
    pub model_identifier: String,
    /// The GUID.
    pub guid: String,
    /// The variables.
    pub vars: Variables,
    /// Number of event indicators.
    pub event_indicators: usize,
    /// The archive's size in bytes, and the shared object's.
    pub bytes: u64,
    /// The shared object's size in bytes.
    pub binary_bytes: u64,
}

/// A model identifier from a file stem: a C identifier (FMI 2.0, section 2.2.1), other
/// characters replaced by `_`.
pub fn model_identifier(stem: &str) -> String {
    let mut id: String =
        stem.chars().map(|c| if c.is_ascii_alphanumeric() || c == '_' { c } else { '_' }).collect();
    if id.is_empty() || id.starts_with(|c: char| c.is_ascii_digit()) {
        id.insert(0, '_');
    }
    id
}

/// The files of the sub-models of `netlist`, at any depth, each with its path relative to the
/// model's folder (`parts/eha_plant.ron`): packed beside `model.ron`, where the runtime's parse
/// finds them. A file outside the model's folder has no place there and is refused.
fn included_files(netlist: &Netlist) -> Result<Vec<(String, String)>, String> {
    let dir = Path::new(&netlist.source.name).parent().unwrap_or(Path::new(""));
    let mut out = Vec::new();
    let mut todo: Vec<&kirchhoff_netlist::SubmodelInfo> = netlist.submodels.iter().collect();
    while let Some(sub) = todo.pop() {
        todo.extend(&sub.children);
        let path = Path::new(&sub.file);
        let rel = path
            .strip_prefix(dir)
            .ok()
            .filter(|r| r.components().all(|c| matches!(c, std::path::Component::Normal(_))))
            .ok_or_else(|| {
                format!(
                    "sub-model `{}`: its file {} is outside the model's folder {}; an FMU packs the files \
                     of its sub-models beside the model, so they must lie in its folder or below",
                    sub.name,
                    path.display(),
                    dir.display()
                )
            })?;
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let rel = rel.to_string_lossy().into_owned();
        if !out.iter().any(|(r, _)| *r == rel) {
            out.push((rel, text));
        }
    }
    Ok(out)
}

/// The model's description: its leading comment's first sentence (the comment lines joined, up
/// to the first full stop followed by a space or the end), or `None` without a leading comment.
fn description(text: &str) -> Option<String> {
    let mut joined = String::new();
    for line in text.lines().map(str::trim) {
        let Some(c) = line.strip_prefix("//") else { break };
        let c = c.trim();
        if c.is_empty() {
            if joined.is_empty() {
                continue;
            }
            break;
        }
        if !joined.is_empty() {
            joined.push(' ');
        }
        joined.push_str(c);
    }
    if joined.is_empty() {
        return None;
    }
    let end = joined.find(". ").map_or(joined.len(), |k| k + 1);
    Some(joined[..end].to_string())
}

/// Writes the FMU of `netlist` (read from `text`) to `out`, with the runtime shared object
/// `runtime`.
pub fn export(
    netlist: &Netlist,
    text: &str,
    runtime: &Path,
    out: &Path,
    kinds: Kinds,
) -> Result<Exported, String> {
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("model");
    let id = model_identifier(stem);
    let mut dae = kirchhoff_compiler::compile(netlist).map_err(|d| d.to_string())?;
    let vars = Variables::new(netlist, &dae)?;
    let deps = dependencies(&mut dae, &vars);
    let guid = guid(text, kinds);
    let s = &netlist.simulation;
    let description = description(text).unwrap_or_else(|| stem.to_string());
    let header = Header {
        model_name: &id,
        guid: &guid,
        description: &description,
        event_indicators: dae.surfaces.len(),
        start: s.start,
        stop: s.stop,
        tolerance: s.rtol,
        step: s.output_step,
        kinds,
    };
    let xml = model_description(&header, &vars, &deps);
    let binary = std::fs::read(runtime)
        .map_err(|e| format!("cannot read the FMU runtime {}: {e}", runtime.display()))?;
    let file = std::fs::File::create(out).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflate = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let exec = deflate.unix_permissions(0o755);
    let io = |e: std::io::Error| format!("writing {}: {e}", out.display());
    let zerr = |e: zip::result::ZipError| format!("writing {}: {e}", out.display());
    zip.start_file("modelDescription.xml", deflate).map_err(zerr)?;
    zip.write_all(xml.as_bytes()).map_err(io)?;
    zip.add_directory("binaries/", deflate).map_err(zerr)?;
    zip.add_directory("binaries/linux64/", deflate).map_err(zerr)?;
    zip.start_file(format!("binaries/linux64/{id}.so"), exec).map_err(zerr)?;
    zip.write_all(&binary).map_err(io)?;
    zip.add_directory("resources/", deflate).map_err(zerr)?;
    zip.start_file(format!("resources/{MODEL_FILE}"), deflate).map_err(zerr)?;
    zip.write_all(text.as_bytes()).map_err(io)?;
    for (rel, sub_text) in included_files(netlist)? {
        zip.start_file(format!("resources/{rel}"), deflate).map_err(zerr)?;
        zip.write_all(sub_text.as_bytes()).map_err(io)?;
    }
    zip.finish().map_err(zerr)?;
    let bytes = std::fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    Ok(Exported {
        model_identifier: id,
        guid,
        event_indicators: dae.surfaces.len(),
        vars,
        bytes,
        binary_bytes: binary.len() as u64,
    })
}

#[cfg(test)]
mod tests {
    use super::{description, model_identifier};

    /// The leading comment's first sentence, across its lines.
    #[test]
    fn the_description_is_the_first_sentence() {
        let text = "// EHA plant of a control surface, after \"Creation of Virtual\n// Environment\". More text.\n(version: 1)";
        assert_eq!(
            description(text).as_deref(),
            Some("EHA plant of a control surface, after \"Creation of Virtual Environment\".")
        );
        assert_eq!(description("(version: 1)"), None);
    }

    /// FMI 2.0 requires the model identifier to be a C identifier: letters, digits and `_`, not
    /// starting with a digit.
    #[test]
    fn identifiers_are_c_identifiers() {
        assert_eq!(model_identifier("eha_plant"), "eha_plant");
        assert_eq!(model_identifier("eha-plant v2"), "eha_plant_v2");
        assert_eq!(model_identifier("2eha"), "_2eha");
    }
}
