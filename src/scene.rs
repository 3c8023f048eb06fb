//! Scene files, read and validated in this one place: one flat JSON object
//! whose keys are the simulated scene's ([`sim::Scene`]: the pan, the rice,
//! the grids, the step, the model parameters) plus `fusion`
//! ([`FusionParams`]: the filter and its constants). Every key may be left
//! out (its default is used; under `"model": "thesis"` the fusion's filter
//! defaults to `clipped_vqf`, the one the thesis traces were made with); an
//! unknown key anywhere is refused by name.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::fusion::{Filter, FusionParams};
use crate::sim::{self, SceneError};

/// A scene file: what the simulator simulates and how the fusion reads the remote.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SceneFile {
    /// The simulated scene.
    pub sim: sim::Scene,
    /// The fusion's parameters (the file's `fusion` key).
    pub fusion: FusionParams,
}

/// Why a scene file was refused: each names the file, and the key where one is at fault.
#[derive(Debug, thiserror::Error)]
pub enum SceneFileError {
    /// The file could not be read.
    #[error("cannot read the scene file {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Not JSON, an unknown key or a wrong type.
    #[error("scene file {}: {source}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// What serde said.
        source: serde_json::Error,
    },
    /// A value out of range or a pan that cannot be built.
    #[error("scene file {}: {source}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Which key, and why.
        source: SceneError,
    },
}

impl SceneFile {
    /// Reads and validates a scene file.
    pub fn read(path: &Path) -> Result<Self, SceneFileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| SceneFileError::Read { path: path.to_path_buf(), source })?;
        Self::parse(&text, path)
    }

    /// Parses and validates a scene file's text (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Self, SceneFileError> {
        let scene: Self =
            serde_json::from_str(text).map_err(|source| SceneFileError::Parse { path: path.to_path_buf(), source })?;
        scene.validate().map_err(|source| SceneFileError::Invalid { path: path.to_path_buf(), source })?;
        Ok(scene)
    }

    /// Checks every value (the simulator checks its part again when it starts).
    pub fn validate(&self) -> Result<(), SceneError> {
        if let Some((key, value, range)) = self.fusion.out_of_range() {
            return Err(SceneError::Range { key, value, range });
        }
        self.sim.validate().map(|_| ())
    }
}

/// The simulated scene's keys and `fusion`, flat in one object.
impl Serialize for SceneFile {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::Error;
        let mut value = serde_json::to_value(&self.sim).map_err(S::Error::custom)?;
        let fusion = serde_json::to_value(&self.fusion).map_err(S::Error::custom)?;
        match value.as_object_mut() {
            Some(map) => map.insert("fusion".into(), fusion),
            None => return Err(S::Error::custom("the simulated scene is not a JSON object")),
        };
        value.serialize(serializer)
    }
}

/// `fusion` is taken out first; the rest must be the simulated scene's keys
/// and nothing else (`serde(flatten)` would accept unknown keys here).
impl<'de> Deserialize<'de> for SceneFile {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let mut value = serde_json::Value::deserialize(deserializer)?;
        let fusion = match value.as_object_mut() {
            Some(map) => map.remove("fusion"),
            None => return Err(D::Error::custom("a scene is a JSON object")),
        };
        let sim = named_key::<sim::Scene>(value).map_err(D::Error::custom)?;
        let mut fusion = fusion.unwrap_or_else(|| serde_json::Value::Object(serde_json::Map::new()));
        // the thesis's printed behaviour keeps the fusion it was measured with
        if let (sim::Model::Thesis, Some(keys)) = (sim.model, fusion.as_object_mut()) {
            keys.entry("filter").or_insert_with(|| Filter::ClippedVqf.name().into());
        }
        let fusion =
            serde_json::from_value::<FusionParams>(fusion).map_err(|e| D::Error::custom(format!("fusion: {e}")))?;
        Ok(Self { sim, fusion })
    }
}

/// Deserializes an object of optional keys; an error that does not name
/// its key (serde's "invalid value: integer `-1`, expected usize") gets the
/// key it came from in front: the first that fails alone.
fn named_key<T: serde::de::DeserializeOwned>(value: serde_json::Value) -> Result<T, String> {
    let whole = T::deserialize(&value).map_err(|e| e.to_string());
    whole.map_err(|e| {
        let alone = |(k, v): &(&String, &serde_json::Value)| {
            let one = serde_json::Value::Object([((*k).clone(), (*v).clone())].into_iter().collect());
            T::deserialize(&one).is_err()
        };
        match value.as_object().and_then(|m| m.iter().find(alone)) {
            Some((k, _)) if !e.contains(&format!("`{k}`")) => format!("{k}: {e}"),
            _ => e,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_file_round_trips_flat() {
        let mut scene = SceneFile::default();
        scene.sim.dt = 0.002;
        scene.fusion.translation_time_constant = 0.3;
        let value = serde_json::to_value(&scene).unwrap();
        assert!(value.get("dt").is_some() && value.get("fusion").is_some() && value.get("sim").is_none());
        assert_eq!(serde_json::from_value::<SceneFile>(value).unwrap(), scene);
    }

    #[test]
    fn unknown_keys_are_refused_at_the_top_and_in_fusion() {
        for (text, key) in [(r#"{"dtt": 1}"#, "dtt"), (r#"{"fusion": {"filtre": "cheap"}}"#, "filtre")] {
            let e = SceneFile::parse(text, Path::new("s.json")).unwrap_err().to_string();
            assert!(e.contains(&format!("unknown field `{key}`")) && e.contains("s.json"), "{e}");
        }
    }

    #[test]
    fn the_thesis_model_keeps_the_fusion_of_its_traces_unless_told() {
        let parse = |text| SceneFile::parse(text, Path::new("s.json")).unwrap().fusion;
        assert_eq!(parse(r#"{"model": "thesis"}"#), FusionParams::for_filter(Filter::ClippedVqf));
        let given = parse(r#"{"model": "thesis", "fusion": {"rest_time": 0.3}}"#);
        assert_eq!(given, FusionParams { rest_time: 0.3, ..FusionParams::for_filter(Filter::ClippedVqf) });
        assert_eq!(parse(r#"{"model": "thesis", "fusion": {"filter": "vqf"}}"#).filter, Filter::Vqf);
        assert_eq!(parse("{}"), FusionParams::default());
    }

    #[test]
    fn out_of_range_values_name_the_key() {
        let e = SceneFile::parse(r#"{"rice_volume": -1}"#, Path::new("s.json")).unwrap_err();
        assert!(matches!(e, SceneFileError::Invalid { source: SceneError::Range { key: "rice_volume", .. }, .. }));
        let e = SceneFile::parse(r#"{"fusion": {"home_time": 0}}"#, Path::new("s.json")).unwrap_err();
        assert!(
            matches!(e, SceneFileError::Invalid { source: SceneError::Range { key: "fusion.home_time", .. }, .. }),
            "{e}"
        );
    }
}
