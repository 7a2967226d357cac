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
    #[error(
        "model file {path} has format version {found} but this nik reads version {supported}: \
         it was written by a newer nik ({writer}); upgrade nik to load it"
    )]
    NewerFormat {
        path: String,
        found: u64,
        supported: u32,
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
