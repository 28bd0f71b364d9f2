//! Errors of scene loading, import and validation.

/// Everything that can be wrong with a scene or house file: the shared document-file error,
/// which names the file and, where it applies, the JSON path (e.g. `objects[3].assetId`).
pub type SceneError = oon_config::files::FileError;
