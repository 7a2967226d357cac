//! XML reading helpers: positions, required attributes and numbers, each
//! failure a [`UrdfError`] naming the file, line, owner and attribute.

use super::error::{BadAttribute, UrdfError};

pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    pub(super) doc: &'a roxmltree::Document<'a>,
}

impl Ctx<'_> {
    pub(super) fn line(&self, node: roxmltree::Node) -> u32 {
        self.doc.text_pos_at(node.range().start).row
    }

    pub(super) fn element(&self, node: roxmltree::Node, owner: &str, message: String) -> UrdfError {
        UrdfError::Element {
            file: self.file.to_string(),
            line: self.line(node),
            owner: owner.to_string(),
            message,
        }
    }

    pub(super) fn attribute(
        &self,
        node: roxmltree::Node,
        owner: &str,
        attribute: &str,
        value: &str,
        message: String,
    ) -> UrdfError {
        UrdfError::Attribute(Box::new(BadAttribute {
            file: self.file.to_string(),
            line: self.line(node),
            owner: owner.to_string(),
            element: node.tag_name().name().to_string(),
            attribute: attribute.to_string(),
            value: value.to_string(),
            message,
        }))
    }

    /// A required attribute.
    pub(super) fn required<'n>(
        &self,
        node: roxmltree::Node<'n, 'n>,
        owner: &str,
        attribute: &str,
    ) -> Result<&'n str, UrdfError> {
        node.attribute(attribute).ok_or_else(|| {
            self.element(
                node,
                owner,
                format!(
                    "<{}> needs the attribute `{attribute}`",
                    node.tag_name().name()
                ),
            )
        })
    }

    /// `count` finite numbers separated by whitespace.
    pub(super) fn numbers<const N: usize>(
        &self,
        node: roxmltree::Node,
        owner: &str,
        attribute: &str,
        text: &str,
    ) -> Result<[f64; N], UrdfError> {
        let parts: Vec<&str> = text.split_whitespace().collect();
        if parts.len() != N {
            return Err(self.attribute(
                node,
                owner,
                attribute,
                text,
                format!("needs {N} number{}", if N == 1 { "" } else { "s" }),
            ));
        }
        let mut out = [0.0; N];
        for (o, p) in out.iter_mut().zip(&parts) {
            *o = match p.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                Ok(_) => {
                    return Err(self.attribute(
                        node,
                        owner,
                        attribute,
                        text,
                        format!("`{p}` is not a finite number"),
                    ));
                }
                Err(_) => {
                    return Err(self.attribute(
                        node,
                        owner,
                        attribute,
                        text,
                        format!("`{p}` is not a number"),
                    ));
                }
            };
        }
        Ok(out)
    }

    /// An optional attribute of `count` numbers with a default.
    pub(super) fn numbers_or<const N: usize>(
        &self,
        node: roxmltree::Node,
        owner: &str,
        attribute: &str,
        default: [f64; N],
    ) -> Result<[f64; N], UrdfError> {
        match node.attribute(attribute) {
            Some(text) => self.numbers::<N>(node, owner, attribute, text),
            None => Ok(default),
        }
    }
}

pub(super) fn child<'a>(
    node: roxmltree::Node<'a, 'a>,
    name: &str,
) -> Option<roxmltree::Node<'a, 'a>> {
    node.children()
        .find(|c| c.is_element() && c.tag_name().name() == name)
}

/// Checks the nesting depth and element count of XML text before it is
/// parsed: `roxmltree` parses nested elements by recursion, so a deep
/// enough file would overflow the stack. A linear scan of the tags (past
/// comments, CDATA, processing instructions, a DOCTYPE and quoted
/// attribute values) that counts exactly for well-formed text and never
/// less than the parser's recursion for malformed text.
pub(super) fn check_size(
    file: &str,
    text: &str,
    max_depth: usize,
    max_elements: usize,
) -> Result<(), UrdfError> {
    let b = text.as_bytes();
    let find = |from: usize, pat: &[u8]| -> usize {
        b[from.min(b.len())..]
            .windows(pat.len())
            .position(|w| w == pat)
            .map_or(b.len(), |k| from + k + pat.len())
    };
    let (mut depth, mut elements, mut i) = (0usize, 0usize, 0usize);
    while let Some(k) = b[i..].iter().position(|&c| c == b'<') {
        i += k;
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = find(i + 4, b"-->");
        } else if rest.starts_with(b"<![CDATA[") {
            i = find(i + 9, b"]]>");
        } else if rest.starts_with(b"<?") {
            i = find(i + 2, b"?>");
        } else if rest.starts_with(b"<!") {
            // A DOCTYPE (roxmltree refuses a DTD before any element).
            i = find(i + 2, b">");
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            i = find(i + 2, b">");
        } else {
            elements += 1;
            depth += 1;
            if elements > max_elements {
                return Err(UrdfError::TooManyElements {
                    file: file.to_string(),
                    limit: max_elements,
                });
            }
            if depth > max_depth {
                let line = b[..i].iter().filter(|&&c| c == b'\n').count() + 1;
                return Err(UrdfError::TooDeep {
                    file: file.to_string(),
                    line: u32::try_from(line).unwrap_or(u32::MAX),
                    limit: max_depth,
                });
            }
            // To the end of the start tag; `/>` closes it at once.
            i += 1;
            let mut quote = None;
            while i < b.len() {
                let c = b[i];
                i += 1;
                match quote {
                    Some(q) if c == q => quote = None,
                    Some(_) => {}
                    None if c == b'"' || c == b'\'' => quote = Some(c),
                    None if c == b'>' => {
                        if b[i - 2] == b'/' {
                            depth -= 1;
                        }
                        break;
                    }
                    None => {}
                }
            }
        }
    }
    Ok(())
}
