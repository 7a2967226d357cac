//! Writing a chain back as URDF text.

use crate::chain::{Chain, JointKind};

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Chain {
    /// The chain as URDF text: links `base_link`, one per joint and
    /// `tip_link`, each moving joint with its origin (xyz + rpy), axis and
    /// limits (continuous joints without), and a fixed joint `tip` to the
    /// tip link. Numbers are written so that they read back exactly;
    /// reading the text back ([`Chain::from_urdf_str`], default base and
    /// tip) gives a chain with the same FK to rounding (1e-15).
    pub fn to_urdf(&self) -> String {
        let num = |v: f64| format!("{v:?}");
        let v3 = |v: [f64; 3]| format!("{} {} {}", num(v[0]), num(v[1]), num(v[2]));
        let rpy3 = |m: &crate::transform::Mat3| {
            let (r, p, y) = crate::transform::to_rpy(m);
            v3([r, p, y])
        };
        let taken = |name: &str| {
            name == self.base_link()
                || name == self.tip_link()
                || self.joints().iter().any(|j| j.name == name)
        };
        let mut links = vec![self.base_link().to_string()];
        for j in self.joints() {
            let mut l = format!("{}_link", j.name);
            while taken(&l) || links.contains(&l) {
                l.push('_');
            }
            links.push(l);
        }
        let mut tip_joint = "tip".to_string();
        while taken(&tip_joint) {
            tip_joint.push('_');
        }
        let mut out = format!(
            "<?xml version=\"1.0\"?>\n<!-- written by nik from the chain \"{}\" ({} to {}) -->\n<robot name=\"{}\">\n",
            xml_escape(self.name()).replace("--", "- -"),
            xml_escape(self.base_link()).replace("--", "- -"),
            xml_escape(self.tip_link()).replace("--", "- -"),
            xml_escape(self.name())
        );
        for l in links.iter().map(String::as_str).chain([self.tip_link()]) {
            out += &format!("  <link name=\"{}\"/>\n", xml_escape(l));
        }
        for (i, j) in self.joints().iter().enumerate() {
            out += &format!(
                "  <joint name=\"{}\" type=\"{}\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    <origin xyz=\"{}\" rpy=\"{}\"/>\n    <axis xyz=\"{}\"/>\n",
                xml_escape(&j.name),
                j.kind.as_str(),
                xml_escape(&links[i]),
                xml_escape(&links[i + 1]),
                v3(j.origin.translation),
                rpy3(&j.origin.rotation),
                v3(j.axis),
            );
            if j.kind != JointKind::Continuous {
                out += &format!(
                    "    <limit lower=\"{}\" upper=\"{}\" effort=\"0\" velocity=\"0\"/>\n",
                    num(j.min),
                    num(j.max)
                );
            }
            out += "  </joint>\n";
        }
        out += &format!(
            "  <joint name=\"{}\" type=\"fixed\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    <origin xyz=\"{}\" rpy=\"{}\"/>\n  </joint>\n</robot>\n",
            xml_escape(&tip_joint),
            xml_escape(links.last().expect("the base link")),
            xml_escape(self.tip_link()),
            v3(self.tip().translation),
            rpy3(&self.tip().rotation),
        );
        out
    }
}
