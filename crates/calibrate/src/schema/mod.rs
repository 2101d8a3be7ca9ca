//! Every kind of file ballplate reads, and its JSON Schema: the scene, sweep and plant-fragment
//! schemas of `ballplate_lab::schema` and the calibration's own, from the type that reads it.
//! The catalogue lives in this crate because it is the one library that reads them all; the
//! reference page (`scenes/README.md`, [`reference_page`]) and `ballplate scene --schema` are
//! written from it.

mod reference_page;

pub use reference_page::reference_page;

use crate::file::RawFile as CalibrationFile;
use ballplate_lab::schema::{
    committed_text, plant_schema, rigs_schema, scene_schema, schema_for, sweep_schema,
};
use serde_json::Value;

/// The kinds of TOML file ballplate reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// One experiment (`ballplate run`, `check`).
    Scene,
    /// A grid of scene variants (`ballplate sweep`).
    Sweep,
    /// A calibration (`ballplate calibrate`).
    Calibration,
    /// Plant keys only (`--plant`, what `calibrate` writes).
    Plant,
    /// The plausible rigs a comparison runs over (`ballplate compare --rigs`).
    Rigs,
}

impl FileKind {
    /// Every kind, in the reference page's order.
    pub const ALL: [FileKind; 5] = [
        FileKind::Scene,
        FileKind::Sweep,
        FileKind::Calibration,
        FileKind::Plant,
        FileKind::Rigs,
    ];

    /// The kind's short name, as in its schema's file name.
    pub fn name(self) -> &'static str {
        match self {
            FileKind::Scene => "scene",
            FileKind::Sweep => "sweep",
            FileKind::Calibration => "calibration",
            FileKind::Plant => "plant",
            FileKind::Rigs => "rigs",
        }
    }

    /// The schema's file name under `scenes/schema/`.
    pub fn schema_file(self) -> String {
        format!("{}.schema.json", self.name())
    }

    /// The kind named `name` (see [`FileKind::name`]).
    pub fn from_name(name: &str) -> Option<FileKind> {
        FileKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// The JSON Schema (draft 07, which taplo and most editors read) of one kind of file.
pub fn schema(kind: FileKind) -> Value {
    match kind {
        FileKind::Scene => scene_schema(),
        FileKind::Sweep => sweep_schema(),
        FileKind::Calibration => schema_for::<CalibrationFile>("ballplate calibration"),
        FileKind::Plant => plant_schema(),
        FileKind::Rigs => rigs_schema(),
    }
}

/// The schema as committed: pretty JSON with a final newline.
pub fn schema_text(kind: FileKind) -> String {
    committed_text(&schema(kind))
}
