//! A bounded YAML loader over yaml-rust2's event parser.
//!
//! `YamlLoader` copies an aliased node for every alias and recurses once per nesting level, so a
//! "billion laughs" file (nested anchors and aliases) expands exponentially and a deeply nested
//! one overflows the stack. This loader builds the same [`Yaml`] values iteratively, refusing
//! nesting deeper than [`MAX_NESTING`], more than [`MAX_YAML_ALIASES`] aliases, and more than
//! [`MAX_YAML_NODES`] nodes after alias expansion — before it allocates them.

use yaml_rust2::parser::{Parser, Tag};
use yaml_rust2::scanner::TScalarStyle;
use yaml_rust2::yaml::Hash;
use yaml_rust2::{Event, Yaml};

use super::bad;
use physv2a_core::Result;
use physv2a_core::limits::{MAX_NESTING, MAX_YAML_ALIASES, MAX_YAML_NODES};

/// A collection being built: its value, anchor id, pending key (mappings) and node count.
struct Open {
    node: Yaml,
    anchor: usize,
    key: Option<Yaml>,
    count: usize,
}

fn scalar(v: String, style: TScalarStyle, tag: Option<&Tag>) -> Yaml {
    if style != TScalarStyle::Plain {
        return Yaml::String(v);
    }
    if let Some(t) = tag
        && t.handle == "tag:yaml.org,2002:"
    {
        return match t.suffix.as_str() {
            "str" => Yaml::String(v),
            "int" => v.parse::<i64>().map_or(Yaml::BadValue, Yaml::Integer),
            "float" => {
                if v.parse::<f64>().is_ok() {
                    Yaml::Real(v)
                } else {
                    Yaml::BadValue
                }
            }
            _ => Yaml::from_str(&v),
        };
    }
    Yaml::from_str(&v)
}

/// Parses every document of `text` (from `src`, named in errors).
pub(crate) fn load(text: &str, src: &str) -> Result<Vec<Yaml>> {
    let mut parser = Parser::new_from_str(text);
    let mut docs = Vec::new();
    let mut stack: Vec<Open> = Vec::new();
    let mut anchors: std::collections::HashMap<usize, (Yaml, usize)> =
        std::collections::HashMap::new();
    let mut aliases = 0usize;
    let mut nodes = 0usize;
    let mut doc: Option<Yaml> = None;
    let err = |m: &yaml_rust2::scanner::Marker, msg: String| {
        bad(
            src,
            format!("line {} column {}", m.line(), m.col() + 1),
            msg,
        )
    };
    loop {
        let (ev, mark) = parser
            .next_token()
            .map_err(|e| bad(src, "(document)", e.to_string()))?;
        // A finished node: (value, anchor, node count).
        let done: Option<(Yaml, usize, usize)> = match ev {
            Event::StreamEnd => break,
            Event::Nothing | Event::StreamStart => None,
            Event::DocumentStart => {
                anchors.clear();
                None
            }
            Event::DocumentEnd => {
                docs.push(doc.take().unwrap_or(Yaml::BadValue));
                None
            }
            Event::SequenceStart(anchor, _) | Event::MappingStart(anchor, _) => {
                if stack.len() >= MAX_NESTING {
                    return Err(err(
                        &mark,
                        format!("nesting deeper than {MAX_NESTING} levels"),
                    ));
                }
                let node = if matches!(ev, Event::SequenceStart(..)) {
                    Yaml::Array(Vec::new())
                } else {
                    Yaml::Hash(Hash::new())
                };
                stack.push(Open {
                    node,
                    anchor,
                    key: None,
                    count: 1,
                });
                None
            }
            Event::SequenceEnd | Event::MappingEnd => {
                let o = stack
                    .pop()
                    .ok_or_else(|| err(&mark, "unbalanced collection end".into()))?;
                Some((o.node, o.anchor, o.count))
            }
            Event::Scalar(v, style, anchor, tag) => {
                Some((scalar(v, style, tag.as_ref()), anchor, 1))
            }
            Event::Alias(id) => {
                aliases += 1;
                if aliases > MAX_YAML_ALIASES {
                    return Err(err(&mark, format!("more than {MAX_YAML_ALIASES} aliases")));
                }
                let (node, count) = anchors
                    .get(&id)
                    .cloned_bounded(nodes, MAX_YAML_NODES)
                    .map_err(|m| err(&mark, m))?;
                Some((node, 0, count))
            }
        };
        let Some((node, anchor, count)) = done else {
            continue;
        };
        nodes = nodes.saturating_add(count);
        if nodes > MAX_YAML_NODES {
            return Err(err(
                &mark,
                format!("more than {MAX_YAML_NODES} nodes after alias expansion"),
            ));
        }
        if anchor > 0 {
            anchors.insert(anchor, (node.clone(), count));
        }
        match stack.last_mut() {
            None => doc = Some(node),
            Some(parent) => {
                parent.count = parent.count.saturating_add(count);
                match &mut parent.node {
                    Yaml::Array(v) => v.push(node),
                    Yaml::Hash(h) => match parent.key.take() {
                        None => parent.key = Some(node),
                        Some(k) => {
                            if h.contains_key(&k) {
                                return Err(err(&mark, format!("{k:?}: duplicated key")));
                            }
                            h.insert(k, node);
                        }
                    },
                    _ => {}
                }
            }
        }
    }
    Ok(docs)
}

trait ClonedBounded {
    fn cloned_bounded(self, nodes: usize, max: usize)
    -> std::result::Result<(Yaml, usize), String>;
}

impl ClonedBounded for Option<&(Yaml, usize)> {
    /// Clones an anchored node only if the expansion keeps the node count within `max`.
    fn cloned_bounded(
        self,
        nodes: usize,
        max: usize,
    ) -> std::result::Result<(Yaml, usize), String> {
        match self {
            None => Ok((Yaml::BadValue, 1)),
            Some((y, c)) => {
                if nodes.saturating_add(*c) > max {
                    Err(format!("more than {max} nodes after alias expansion"))
                } else {
                    Ok((y.clone(), *c))
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::load;

    #[test]
    fn reads_what_yaml_loader_reads() {
        let text = "a: 1\nb: [1.5, \"x\", true]\nc: {d: ~}\ne: &x [1, 2]\nf: *x\n";
        let ours = load(text, "t").unwrap();
        let theirs = yaml_rust2::YamlLoader::load_from_str(text).unwrap();
        assert_eq!(ours, theirs);
    }

    #[test]
    fn refuses_alias_bombs_and_deep_nesting() {
        let mut bomb = String::from("a: &a [x, x, x, x, x, x, x, x, x, x]\n");
        let mut prev = 'a';
        for c in 'b'..='t' {
            bomb.push_str(&format!(
                "{c}: &{c} [*{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}, *{prev}]\n"
            ));
            prev = c;
        }
        let e = load(&bomb, "bomb.yaml").unwrap_err().to_string();
        assert!(e.contains("bomb.yaml") && e.contains("alias"), "{e}");
        let deep = "[".repeat(20_000) + &"]".repeat(20_000);
        let e = load(&deep, "deep.yaml").unwrap_err().to_string();
        assert!(e.contains("deep.yaml"), "{e}");
    }
}
