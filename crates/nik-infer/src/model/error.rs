//! What can be wrong with a model or its file.

/// What is wrong with a model or its file.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("cannot read model file {path}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    /// A model or ONNX file refused or not written by nik-fs (its message
    /// names the file and what it is, or the I/O error as its source).
    #[error(transparent)]
    Fs(#[from] nik_fs::FsError),
    #[error("model file {path} is not a valid safetensors file: {message}")]
    Format { path: String, message: String },
    #[error("model file {path}: metadata: {message}")]
    Metadata { path: String, message: String },
    /// The file's `format_version` is newer than this nik reads (nothing
    /// else of the metadata was read: a newer format may change anything).
    #[error(
        "model {path} was written by a newer nik (format {found}); this nik reads formats \
         {oldest}–{newest}: upgrade nik to load it (the file names its writer: {writer})"
    )]
    NewerFormat {
        path: String,
        found: u64,
        /// [`OLDEST_FORMAT_VERSION`](super::OLDEST_FORMAT_VERSION).
        oldest: u32,
        /// [`FORMAT_VERSION`](super::FORMAT_VERSION).
        newest: u32,
        /// `nik <version>` of the writer, or `unknown nik version`.
        writer: String,
    },
    #[error("model file {path}: tensor `{tensor}`: {message}")]
    Tensor {
        path: String,
        tensor: String,
        message: String,
    },
    /// The model was trained for an arm whose geometry differs from the
    /// robot it is asked to serve (see [`Model::check_robot`]).
    #[error(
        "the model was trained for robot `{trained}`, whose geometry differs from robot `{robot}` \
         ({difference}): its answers are for the other arm"
    )]
    OtherRobot {
        trained: String,
        robot: String,
        difference: String,
    },
    #[error("model file {path}: field `{field}`: {message}")]
    Invalid {
        path: String,
        field: String,
        message: String,
    },
}

/// A file of format `found`, newer than this nik reads, written by `writer`.
pub(crate) fn newer_format(path: &str, found: u64, writer: String) -> ModelError {
    ModelError::NewerFormat {
        path: path.to_string(),
        found,
        oldest: super::OLDEST_FORMAT_VERSION,
        newest: super::FORMAT_VERSION,
        writer,
    }
}

pub(crate) fn invalid(
    path: &str,
    field: impl Into<String>,
    message: impl Into<String>,
) -> ModelError {
    ModelError::Invalid {
        path: path.to_string(),
        field: field.into(),
        message: message.into(),
    }
}

pub(crate) fn tensor_err(
    path: &str,
    tensor: impl Into<String>,
    message: impl Into<String>,
) -> ModelError {
    ModelError::Tensor {
        path: path.to_string(),
        tensor: tensor.into(),
        message: message.into(),
    }
}
