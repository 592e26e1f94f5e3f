//! One entry point for every kind of arm file: a RON model, a RON file that points at a URDF,
//! or a URDF.

use crate::{import_urdf_file, UrdfError, UrdfImport, UrdfModelFile, UrdfOptions};
use rst_kinematics::ArmModel;
use std::path::Path;

/// An arm loaded by [`load_arm`].
#[derive(Clone, Debug)]
pub enum ArmSource {
    /// A RON model file.
    Ron(Box<ArmModel>),
    /// A URDF (directly or through a RON option file), with the import's extras.
    Urdf(Box<UrdfImport>),
}

impl ArmSource {
    /// The arm model.
    pub fn model(&self) -> &ArmModel {
        match self {
            ArmSource::Ron(m) => m,
            ArmSource::Urdf(u) => &u.model,
        }
    }

    /// The arm model, by value.
    pub fn into_model(self) -> ArmModel {
        match self {
            ArmSource::Ron(m) => *m,
            ArmSource::Urdf(u) => u.model,
        }
    }
}

/// Whether `path` names a URDF file (extension `.urdf` or `.xml`, any case).
pub fn is_urdf_path(path: impl AsRef<Path>) -> bool {
    path.as_ref()
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.eq_ignore_ascii_case("urdf") || e.eq_ignore_ascii_case("xml"))
        .unwrap_or(false)
}

/// Load an arm from `path`:
/// - a URDF file (see [`is_urdf_path`]): imported with `overrides` as the options;
/// - a RON file with a top-level `urdf` field ([`UrdfModelFile`]): its URDF (relative to the
///   RON file) imported with the file's options, each overridden by a field `overrides` sets;
/// - any other RON file: an rst model ([`ArmModel::from_ron_file`]); `overrides` unused.
pub fn load_arm(path: impl AsRef<Path>, overrides: &UrdfOptions) -> Result<ArmSource, UrdfError> {
    let path = path.as_ref();
    if is_urdf_path(path) {
        return Ok(ArmSource::Urdf(Box::new(import_urdf_file(
            path, overrides,
        )?)));
    }
    let file = path.display().to_string();
    let text = rst_core::source::read_text(path).map_err(|e| UrdfError::Io {
        file: file.clone(),
        message: e.kind.to_string(),
    })?;
    if rst_core::source::locate(&text, "urdf").is_some() {
        let spec: UrdfModelFile = rst_core::source::from_ron_str(&file, &text)
            .map_err(|e| UrdfError::Source(Box::new(e)))?;
        let urdf = path
            .parent()
            .unwrap_or_else(|| Path::new(""))
            .join(&spec.urdf);
        let options = spec.options.overridden_by(overrides);
        return Ok(ArmSource::Urdf(Box::new(import_urdf_file(urdf, &options)?)));
    }
    Ok(ArmSource::Ron(Box::new(ArmModel::from_ron_str(
        &file, &text,
    )?)))
}
