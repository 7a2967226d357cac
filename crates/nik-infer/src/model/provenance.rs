//! Where a model's arm came from: the SHA-256 of the URDF file it was
//! trained on, recorded in the model and compared with the file an arm is
//! loaded from later.

use std::path::Path;

use sha2::{Digest, Sha256};

use super::Model;

/// SHA-256 (hex) of the file at `path`: what a model records of the URDF
/// file its arm came from.
pub fn urdf_sha256(path: &Path) -> std::io::Result<String> {
    let digest = Sha256::digest(std::fs::read(path)?);
    Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
}

/// How the URDF file an arm is loaded from relates to the one a model was
/// trained on.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum UrdfProvenance {
    /// The model records no URDF file (a DH arm, or an older model).
    NotRecorded,
    /// The same file, byte for byte.
    Same,
    /// Another file (edited, or another copy): whether its chain is the
    /// model's is [`Model::check_robot`]'s question.
    Changed { recorded: String, now: String },
}

impl Model {
    /// Records the URDF file at `path` as the one this model's arm came
    /// from.
    pub fn record_urdf(&mut self, path: &Path) -> std::io::Result<()> {
        self.meta.urdf_sha256 = Some(urdf_sha256(path)?);
        Ok(())
    }

    /// How the URDF file at `path` relates to the one this model was
    /// trained on.
    pub fn urdf_provenance(&self, path: &Path) -> std::io::Result<UrdfProvenance> {
        let Some(recorded) = &self.meta.urdf_sha256 else {
            return Ok(UrdfProvenance::NotRecorded);
        };
        let now = urdf_sha256(path)?;
        Ok(if now == *recorded {
            UrdfProvenance::Same
        } else {
            UrdfProvenance::Changed {
                recorded: recorded.clone(),
                now,
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hash_is_sha256_and_a_changed_file_is_told_apart() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("arm.urdf");
        std::fs::write(&file, b"abc").unwrap();
        // FIPS 180-2's test vector for "abc".
        assert_eq!(
            urdf_sha256(&file).unwrap(),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        let robot = nik_kinematics::preset("sim").unwrap();
        let mut model = crate::testing::random_model(
            &robot,
            &[4],
            crate::Activation::Tanh,
            crate::OutputMode::Absolute,
            1,
        );
        assert_eq!(
            model.urdf_provenance(&file).unwrap(),
            UrdfProvenance::NotRecorded
        );
        model.record_urdf(&file).unwrap();
        assert_eq!(model.urdf_provenance(&file).unwrap(), UrdfProvenance::Same);
        std::fs::write(&file, b"abd").unwrap();
        assert!(matches!(
            model.urdf_provenance(&file).unwrap(),
            UrdfProvenance::Changed { .. }
        ));
        assert!(
            model
                .urdf_provenance(&dir.path().join("gone.urdf"))
                .is_err()
        );
    }
}
