//! nik's arm viewer: a robot following one or more tracked paths (a
//! solver's joints per step, or an arm's recorded joint states), the
//! target path and the obstacles of a world, written as one
//! self-contained HTML file that opens from disk (no network, no CDN).
//!
//! [`Scene`] turns the robot and its [`Track`]s into the page's data (the
//! arm's points at every step from nik's FK, so the page computes no
//! kinematics); [`html`] embeds it as JSON next to the viewer's script and
//! style, `assets/view.js` and `assets/view.css`, written for nik and kept
//! in this crate (a Canvas 2-D renderer with its own orbit camera). The
//! page exposes `window.nikView` (play, pause, seek, project a point to a
//! pixel) for the browser tests.
//!
//! Also here: [`Recording`]s (joint states over time, CSV) and a URDF
//! chain's visual geometry merged per frame ([`urdf_visuals`]). World
//! files ([`World`], docs/WORLD.md) and [`mesh`] loading (STL, COLLADA,
//! OBJ, `package://` resolution, simplification) are nik-scene's, shared
//! with collision checking (nik-collide), and re-exported here.
//!
//! This crate must not depend on learning, inference or ROS crates: it
//! takes plain joints and errors, and uses nik-kinematics for FK,
//! nik-scene for geometry and nik-fs to write.

mod recording;
mod scene;
mod visual;

pub use nik_scene::mesh;

use std::path::Path;

pub use nik_scene::{MAX_WORLD_M, Object, Shape, WORLD_MESH_TRIANGLES, World, WorldError};
pub use recording::{MAX_RECORDED_JOINT, Recording, RecordingError};
pub use scene::{PLAY_SECONDS, Scene, SceneError, Track};
pub use visual::{FrameVisual, VISUAL_TRIANGLES, VisualError, urdf_visuals};

const TEMPLATE: &str = include_str!("../assets/view.html");
const SCRIPT: &str = include_str!("../assets/view.js");
const STYLE: &str = include_str!("../assets/view.css");

/// Escapes text for HTML element content and attribute values.
fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page of `scene`: the template with the style, the script and the
/// scene's JSON inlined (`</` written `<\/` so no string in the data can
/// close the script element).
pub fn html(scene: &Scene, title: &str) -> String {
    let json = scene.to_json().replace("</", "<\\/");
    TEMPLATE
        .replace("{{TITLE}}", &escape_html(title))
        .replace("{{STYLE}}", STYLE)
        .replace("{{SCENE}}", &json)
        .replace("{{SCRIPT}}", SCRIPT)
}

/// Stages the page of `scene` at `file` into `set` (written when the
/// caller commits it).
pub fn stage_into(
    set: &mut nik_fs::OutputSet,
    scene: &Scene,
    title: &str,
    file: &Path,
) -> Result<(), nik_fs::FsError> {
    set.stage(file, html(scene, title).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_is_self_contained_and_the_data_cannot_close_its_script() {
        let robot = nik_kinematics::preset("sim").unwrap();
        let track = Track {
            solver: "</script><b>".into(),
            joints: vec![robot.home().to_vec(); 2],
            ..Track::default()
        };
        let scene = Scene::new(&robot, "x", &[], &[track], None).unwrap();
        let page = html(&scene, "a <title> & more");
        assert!(page.contains("a &lt;title&gt; &amp; more"));
        assert!(!page.contains("</script><b>"));
        assert!(page.contains("<\\/script><b>"));
        for remote in ["http://", "https://", "//cdn", "<link", " src="] {
            assert!(!page.contains(remote), "{remote}");
        }
        assert!(!page.contains("{{"));
    }
}
