//! A streaming pre-check of URDF text, before urdf-rs builds its tree.
//!
//! urdf-rs parses with a recursive XML builder (deeply nested input overflows the stack) and
//! reports attribute errors without saying which joint or link they belong to. This pass reads
//! the XML as a flat event stream (quick-xml, no recursion) and refuses, naming the element:
//! nesting deeper than [`MAX_NESTING`], more than [`MAX_URDF_ELEMENTS`] links and joints, an
//! unknown joint `type`, and number lists of the wrong length or with non-numbers in the
//! attributes the kinematics reads (`xyz`, `rpy`, `limit`, `mimic`).

use quick_xml::events::{BytesStart, Event};

use crate::limits::{MAX_NESTING, MAX_URDF_ELEMENTS};
use crate::{Error, Result};

const JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

fn parse_err(origin: &str, message: String) -> Error {
    Error::UrdfParse {
        origin: origin.to_owned(),
        message,
    }
}

fn elem_err(origin: &str, element: &str, message: String) -> Error {
    Error::UrdfModel {
        origin: origin.to_owned(),
        element: element.to_owned(),
        message,
    }
}

fn attr(e: &BytesStart<'_>, key: &str) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.as_ref() == key.as_bytes())
        .and_then(|a| a.unescape_value().ok().map(|v| v.into_owned()))
}

/// Checks `text`; `origin` names the source in errors.
pub(crate) fn precheck(text: &str, origin: &str) -> Result<()> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut depth = 0usize;
    let mut elements = 0usize;
    // The enclosing <joint> or <link> (depth at which it opened, label).
    let mut owner: Option<(usize, String)> = None;
    loop {
        let ev = reader.read_event().map_err(|e| {
            parse_err(
                origin,
                format!("XML error at byte {}: {e}", reader.buffer_position()),
            )
        })?;
        let (e, empty) = match &ev {
            Event::Eof => break,
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                depth = depth.saturating_sub(1);
                if owner.as_ref().is_some_and(|(d, _)| *d == depth) {
                    owner = None;
                }
                continue;
            }
            _ => continue,
        };
        if depth >= MAX_NESTING {
            return Err(parse_err(
                origin,
                format!("elements nested deeper than {MAX_NESTING} levels"),
            ));
        }
        let name = e.name();
        let tag = std::str::from_utf8(name.as_ref()).unwrap_or("?").to_owned();
        // Links and joints directly under <robot> own the attributes inside them.
        if depth == 1 && (tag == "joint" || tag == "link") {
            elements += 1;
            if elements > MAX_URDF_ELEMENTS {
                return Err(parse_err(
                    origin,
                    format!("more than {MAX_URDF_ELEMENTS} links and joints"),
                ));
            }
            let label = format!("{tag} \"{}\"", attr(e, "name").unwrap_or_default());
            if tag == "joint" {
                let ty = attr(e, "type").unwrap_or_default();
                if !JOINT_TYPES.contains(&ty.as_str()) {
                    return Err(elem_err(
                        origin,
                        &label,
                        format!(
                            "type \"{ty}\" is not a URDF joint type ({})",
                            JOINT_TYPES.join(", ")
                        ),
                    ));
                }
            }
            if !empty {
                owner = Some((depth, label));
            }
        } else if let Some((_, label)) = &owner {
            let lists: &[(&str, usize)] = match tag.as_str() {
                "origin" => &[("xyz", 3), ("rpy", 3)],
                "axis" => &[("xyz", 3)],
                "limit" => &[("lower", 1), ("upper", 1), ("effort", 1), ("velocity", 1)],
                "mimic" => &[("multiplier", 1), ("offset", 1)],
                _ => &[],
            };
            for (key, n) in lists {
                let Some(v) = attr(e, key) else { continue };
                let parts: Vec<&str> = v.split_whitespace().collect();
                let ok = parts.len() == *n && parts.iter().all(|p| p.parse::<f64>().is_ok());
                if !ok {
                    return Err(elem_err(
                        origin,
                        label,
                        format!(
                            "<{tag} {key}=\"{v}\">: expected {n} number{}",
                            if *n == 1 { "" } else { "s" }
                        ),
                    ));
                }
            }
        }
        if !empty {
            depth += 1;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::precheck;

    #[test]
    fn deep_nesting_is_refused_without_recursion() {
        let text = format!(
            "<robot name=\"r\">{}{}</robot>",
            "<a>".repeat(50_000),
            "</a>".repeat(50_000)
        );
        let e = precheck(&text, "deep.urdf").unwrap_err().to_string();
        assert!(e.contains("deep.urdf") && e.contains("nested"), "{e}");
    }

    #[test]
    fn attribute_errors_name_the_joint() {
        let j = |body: &str| {
            format!(
                "<robot name=\"r\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j1\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/>{body}</joint></robot>"
            )
        };
        for body in [
            "<origin xyz=\"0 0 x\"/>",
            "<origin xyz=\"0 0\"/>",
            "<limit lower=\"a\" upper=\"1\" effort=\"1\" velocity=\"1\"/>",
        ] {
            let e = precheck(&j(body), "r.urdf").unwrap_err().to_string();
            assert!(e.contains("joint \"j1\""), "{body}: {e}");
        }
        let bogus = "<robot name=\"r\"><joint name=\"j9\" type=\"hinge\"/></robot>";
        let e = precheck(bogus, "r.urdf").unwrap_err().to_string();
        assert!(e.contains("joint \"j9\"") && e.contains("hinge"), "{e}");
        assert!(precheck(&j("<origin xyz=\"0 0 1\" rpy=\"0 0 0\"/>"), "r").is_ok());
    }
}
