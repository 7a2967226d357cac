//! URDF robot files: chain selection (base, tip, branching), joint kinds,
//! a typed error naming the element and attribute for every malformed
//! file, and the writer (`Chain::to_urdf`) reading back to the same FK.

use std::path::PathBuf;

use nik_kinematics::{Chain, JointKind, UrdfError};

mod chains;
mod issue22;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

/// A three-joint arm with a two-finger gripper (the tree branches at
/// `hand`), in which `{elbow}` is replaced by the elbow joint's body.
fn arm(elbow: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="tiny">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="hand"/>
  <link name="left"/><link name="right"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/>
    {elbow}
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="fore"/><child link="hand"/>
    <origin xyz="0.2 0 0"/>
  </joint>
  <joint name="finger_l" type="prismatic">
    <parent link="hand"/><child link="left"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04"/>
  </joint>
  <joint name="finger_r" type="prismatic">
    <parent link="hand"/><child link="right"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04"/>
    <mimic joint="finger_l"/>
  </joint>
</robot>"#
    )
}

const GOOD_ELBOW: &str =
    r#"<origin xyz="0.3 0 0" rpy="0 0.5 0"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/>"#;

fn load(text: &str, base: Option<&str>, tip: Option<&str>) -> Result<Chain, UrdfError> {
    Chain::from_urdf_str(text, "tiny.urdf", base, tip)
}

fn err(text: &str, tip: Option<&str>) -> String {
    load(text, None, tip).unwrap_err().to_string()
}
