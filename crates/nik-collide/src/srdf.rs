//! The one part of an SRDF file collision checking reads: its
//! `<disable_collisions link1="A" link2="B" reason="R"/>` elements.

use std::path::{Path, PathBuf};

/// An SRDF file refused.
#[derive(Debug, thiserror::Error)]
pub enum SrdfError {
    #[error("cannot read SRDF file {}: {source}", file.display())]
    Read {
        file: PathBuf,
        source: std::io::Error,
    },
    /// Not XML; roxmltree's message carries the line and column.
    #[error("SRDF file {}: {message}", file.display())]
    Parse { file: PathBuf, message: String },
    #[error("SRDF file {}, line {line}: <disable_collisions> without `{attribute}`", file.display())]
    MissingAttribute {
        file: PathBuf,
        line: u32,
        attribute: &'static str,
    },
    #[error(
        "SRDF file {}, line {line}: `{attribute}` = \"{link}\": the URDF has no link `{link}`",
        file.display()
    )]
    UnknownLink {
        file: PathBuf,
        line: u32,
        attribute: &'static str,
        link: String,
    },
}

/// One `<disable_collisions>` element.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DisabledPair {
    pub link1: String,
    pub link2: String,
    /// As written (`Adjacent`, `Never`, `Default`, ...); empty if absent.
    pub reason: String,
}

/// The disabled pairs of the SRDF `text` (`file` names it in errors);
/// every link must be one of `links` (the URDF's).
pub fn parse_srdf(
    text: &str,
    file: &Path,
    links: &[String],
) -> Result<Vec<DisabledPair>, SrdfError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| SrdfError::Parse {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    let mut out = Vec::new();
    for node in doc
        .descendants()
        .filter(|n| n.has_tag_name("disable_collisions"))
    {
        let line = doc.text_pos_at(node.range().start).row;
        let link = |attribute: &'static str| -> Result<String, SrdfError> {
            let name = node
                .attribute(attribute)
                .ok_or_else(|| SrdfError::MissingAttribute {
                    file: file.to_path_buf(),
                    line,
                    attribute,
                })?;
            if !links.iter().any(|l| l == name) {
                return Err(SrdfError::UnknownLink {
                    file: file.to_path_buf(),
                    line,
                    attribute,
                    link: name.to_string(),
                });
            }
            Ok(name.to_string())
        };
        let (link1, link2) = (link("link1")?, link("link2")?);
        out.push(DisabledPair {
            link1,
            link2,
            reason: node.attribute("reason").unwrap_or("").to_string(),
        });
    }
    Ok(out)
}

/// [`parse_srdf`] of a file.
pub fn read_srdf(file: &Path, links: &[String]) -> Result<Vec<DisabledPair>, SrdfError> {
    let text = std::fs::read_to_string(file).map_err(|source| SrdfError::Read {
        file: file.to_path_buf(),
        source,
    })?;
    parse_srdf(&text, file, links)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_are_read_and_bad_files_named_by_line_and_attribute() {
        let links = ["a", "b", "c"].map(String::from);
        let f = Path::new("r.srdf");
        let ok = "<robot name=\"r\">\n  <disable_collisions link1=\"a\" link2=\"b\" reason=\"Adjacent\"/>\n  <disable_collisions link1=\"b\" link2=\"c\"/>\n</robot>";
        let pairs = parse_srdf(ok, f, &links).unwrap();
        assert_eq!(pairs.len(), 2);
        assert_eq!(pairs[0].reason, "Adjacent");
        assert_eq!(
            (pairs[1].link1.as_str(), pairs[1].link2.as_str()),
            ("b", "c")
        );
        let e = parse_srdf(&ok.replace("link2=\"c\"", "link2=\"zz\""), f, &links)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("r.srdf, line 3: `link2` = \"zz\": the URDF has no link `zz`"),
            "{e}"
        );
        let e = parse_srdf(&ok.replace(" link1=\"b\"", ""), f, &links)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3: <disable_collisions> without `link1`"),
            "{e}"
        );
        let e = parse_srdf(
            "<robot>\n<disable_collisions link1=\"a\" link1=\"b\"/>",
            f,
            &links,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("SRDF file r.srdf: ") && e.contains("2:"),
            "{e}"
        );
    }
}
