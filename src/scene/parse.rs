//! Reading and writing scene TOML: parse errors name the field.

use super::Scene;
use crate::error::{scene_err, Error, Result};

impl Scene {
    /// Parses and validates a scene from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Scene> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let msg = e.message().to_string();
            let field = toml_error_field(&msg, text, e.span());
            scene_err(&field, msg)
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Reads a scene from a file.
    pub fn from_file(path: &std::path::Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::Io(format!("{}: {e}", path.display())))?;
        Scene::from_toml_str(&text)
    }

    /// Serialises back to TOML.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// Names the field of a TOML parse error: from the message (serde names
/// unknown/missing fields) or from the key on the line of the error span.
fn toml_error_field(msg: &str, text: &str, span: Option<std::ops::Range<usize>>) -> String {
    for pat in ["unknown field `", "missing field `"] {
        if let Some(i) = msg.find(pat) {
            let rest = &msg[i + pat.len()..];
            if let Some(j) = rest.find('`') {
                return rest[..j].to_string();
            }
        }
    }
    if let Some(sp) = span {
        let start = sp.start.min(text.len());
        let line_start = text[..start].rfind('\n').map(|i| i + 1).unwrap_or(0);
        let line = text[line_start..].lines().next().unwrap_or("");
        if let Some(eq) = line.find('=') {
            let key = line[..eq].trim();
            // Prefix the enclosing [table] (not for [[arrays]]: no index known).
            let table = text[..line_start]
                .lines()
                .rev()
                .map(str::trim)
                .find(|l| l.starts_with('['))
                .filter(|l| !l.starts_with("[["))
                .and_then(|l| l[1..].split(']').next())
                .map(str::trim);
            return match table {
                Some(t) if !t.is_empty() && !key.contains('.') => format!("{t}.{key}"),
                _ => key.to_string(),
            };
        }
        return line.trim().to_string();
    }
    "(scene)".to_string()
}
