//! The built-in scenes, embedded in the binary from `examples/scenes/`,
//! and [`Scene::load`] (a built-in name or a TOML file).

use super::Scene;
use crate::error::{Error, Result};

const TANK: &str = include_str!("../../examples/scenes/tank.toml");

const DRAIN: &str = include_str!("../../examples/scenes/drain.toml");

const WEIR_GATE: &str = include_str!("../../examples/scenes/weir-gate.toml");

const WEIR: &str = include_str!("../../examples/scenes/weir.toml");

const WEIR_PAPER: &str = include_str!("../../examples/scenes/weir-paper.toml");

const DAMBREAK: &str = include_str!("../../examples/scenes/dambreak.toml");

/// Names of the embedded scenes.
pub const BUILTIN: &[&str] = &[
    "weir",
    "tank",
    "drain",
    "weir-gate",
    "weir-paper",
    "dambreak",
];

/// The built-in scene with case D on the paper's full domain (what
/// `validate weir` and the domain study start from).
pub const PAPER_WEIR: &str = "weir-paper";

/// The default scene of the main job.
pub const DEFAULT_SCENE: &str = "weir";

impl Scene {
    /// One of the embedded scenes by name (see [`BUILTIN`]).
    pub fn builtin(name: &str) -> Result<Scene> {
        let text = match name {
            "tank" => TANK,
            "drain" => DRAIN,
            "weir-gate" => WEIR_GATE,
            "weir" => WEIR,
            "weir-paper" => WEIR_PAPER,
            "dambreak" => DAMBREAK,
            _ => {
                return Err(Error::Input(format!(
                    "no built-in scene `{name}` (built-in: {})",
                    BUILTIN.join(", ")
                )))
            }
        };
        Scene::from_toml_str(text)
    }

    /// A built-in name or a path to a TOML file.
    pub fn load(name_or_path: &str) -> Result<Scene> {
        let path = std::path::Path::new(name_or_path);
        if BUILTIN.contains(&name_or_path) {
            Scene::builtin(name_or_path)
        } else if !path.exists() && !name_or_path.contains('/') && !name_or_path.ends_with(".toml")
        {
            Err(Error::Input(format!(
                "no built-in scene `{name_or_path}` and no such file (built-in: {})",
                BUILTIN.join(", ")
            )))
        } else {
            Scene::from_file(path)
        }
    }
}
