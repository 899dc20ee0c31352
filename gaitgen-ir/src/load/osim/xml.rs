//! The OpenSim document as elements that know where they start, for errors that point into the
//! file.
//!
//! The text is read with quick-xml into a small tree of elements, each with its tag, its `name`
//! attribute, its own text and its children. What never enters the dynamics is skipped without
//! building its elements ([`SKIPPED`]: the muscles alone are nine tenths of a gait model's
//! text). OpenSim writes element names such as `HuntCrossleyForce::ContactParametersSet`; the
//! reader does not resolve namespaces, so they are names like any other.

use crate::error::{Error, Result};
use quick_xml::events::{BytesRef, BytesStart, Event};
use std::borrow::Cow;

/// Elements whose contents the loader never reads (forces, markers, contact geometry, probes,
/// controllers, geometry, wrap objects): skipped as a whole.
pub const SKIPPED: [&str; 7] = [
    "ForceSet",
    "MarkerSet",
    "ContactGeometrySet",
    "ProbeSet",
    "ControllerSet",
    "attached_geometry",
    "WrapObjectSet",
];

struct Node<'i> {
    tag: &'i str,
    start: BytesStart<'i>,
    name: String,
    /// Where the element's `<` is, in bytes from the start of the text.
    offset: usize,
    text: Cow<'i, str>,
    children: Vec<usize>,
}

/// A document: its elements, the first the root.
pub struct Document<'i> {
    text: &'i str,
    nodes: Vec<Node<'i>>,
}

/// The 1-based line and column of byte `offset` of `text`.
fn position(text: &str, offset: usize) -> (usize, usize) {
    let before = &text.as_bytes()[..offset.min(text.len())];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let column = before.iter().rev().take_while(|&&b| b != b'\n').count() + 1;
    (line, column)
}

fn malformed(text: &str, offset: u64, why: impl std::fmt::Display) -> Error {
    let (line, column) = position(text, offset as usize);
    Error::new(format!("malformed XML: {why} at {line}:{column}"))
}

/// The character an entity reference stands for: a character reference or one of XML's five.
fn reference(r: &BytesRef) -> Option<char> {
    if let Ok(Some(c)) = r.resolve_char_ref() {
        return Some(c);
    }
    match &**r {
        b"amp" => Some('&'),
        b"lt" => Some('<'),
        b"gt" => Some('>'),
        b"quot" => Some('"'),
        b"apos" => Some('\''),
        _ => None,
    }
}

impl<'i> Document<'i> {
    /// Reads `text`; a malformed document is an error with its line and column.
    pub fn parse(text: &'i str) -> Result<Document<'i>> {
        let mut reader = quick_xml::Reader::from_str(text);
        let mut doc = Document {
            text,
            nodes: Vec::new(),
        };
        let mut open: Vec<usize> = Vec::new();
        loop {
            let offset = reader.buffer_position();
            let event = reader
                .read_event()
                .map_err(|e| malformed(text, reader.error_position(), e))?;
            let piece: Cow<'i, str> = match event {
                Event::Start(e) => {
                    let tag = &text[offset as usize + 1..][..e.name().as_ref().len()];
                    if SKIPPED.contains(&tag) {
                        reader
                            .read_to_end(e.name())
                            .map_err(|e| malformed(text, reader.error_position(), e))?;
                    } else {
                        open.push(doc.open(e, tag, offset, open.last().copied())?);
                    }
                    continue;
                }
                Event::Empty(e) => {
                    let tag = &text[offset as usize + 1..][..e.name().as_ref().len()];
                    doc.open(e, tag, offset, open.last().copied())?;
                    continue;
                }
                Event::End(_) => {
                    open.pop();
                    continue;
                }
                Event::Eof => break,
                Event::Text(t) => t.decode().map_err(|e| malformed(text, offset, e))?,
                Event::CData(t) => t.decode().map_err(|e| malformed(text, offset, e))?,
                Event::GeneralRef(r) => match reference(&r) {
                    Some(c) => Cow::Owned(c.to_string()),
                    None => return Err(malformed(text, offset, "an unknown entity")),
                },
                _ => continue,
            };
            if let Some(&top) = open.last() {
                let own = &mut doc.nodes[top].text;
                if own.is_empty() {
                    if !piece.trim().is_empty() {
                        *own = piece;
                    }
                } else {
                    own.to_mut().push_str(&piece);
                }
            }
        }
        if let Some(&unclosed) = open.last() {
            let tag = doc.nodes[unclosed].tag;
            return Err(malformed(
                text,
                text.len() as u64,
                format_args!("<{tag}> is never closed"),
            ));
        }
        if doc.nodes.is_empty() {
            return Err(malformed(text, 0, "no root element"));
        }
        Ok(doc)
    }

    /// A new element under `parent` (the root if none), its index.
    fn open(
        &mut self,
        start: BytesStart<'i>,
        tag: &'i str,
        offset: u64,
        parent: Option<usize>,
    ) -> Result<usize> {
        if parent.is_none() && !self.nodes.is_empty() {
            return Err(malformed(self.text, offset, "a second root element"));
        }
        let name = match start.try_get_attribute("name") {
            Ok(Some(a)) => a
                .unescape_value()
                .map_err(|e| malformed(self.text, offset, e))?
                .into_owned(),
            Ok(None) => String::new(),
            Err(e) => return Err(malformed(self.text, offset, e)),
        };
        let id = self.nodes.len();
        if let Some(p) = parent {
            self.nodes[p].children.push(id);
        }
        self.nodes.push(Node {
            tag,
            start,
            name,
            offset: offset as usize,
            text: Cow::Borrowed(""),
            children: Vec::new(),
        });
        Ok(id)
    }
}

/// An element of the document.
#[derive(Clone, Copy)]
pub struct Element<'a, 'i> {
    doc: &'a Document<'i>,
    id: usize,
}

impl<'a, 'i> Element<'a, 'i> {
    /// The document's root element.
    pub fn root(doc: &'a Document<'i>) -> Self {
        Element { doc, id: 0 }
    }

    fn node(&self) -> &'a Node<'i> {
        &self.doc.nodes[self.id]
    }

    /// The tag.
    pub fn tag(&self) -> &'a str {
        self.node().tag
    }

    /// The `name` attribute, or "".
    pub fn name(&self) -> &'a str {
        &self.node().name
    }

    /// The attribute `key`, if the element has it.
    pub fn attribute(&self, key: &str) -> Option<String> {
        let a = self.node().start.try_get_attribute(key).ok()??;
        a.unescape_value().ok().map(|v| v.into_owned())
    }

    /// The line the element starts on.
    pub fn line(&self) -> usize {
        position(self.doc.text, self.node().offset).0
    }

    /// The child elements, in order.
    pub fn elements(&self) -> impl Iterator<Item = Element<'a, 'i>> + use<'a, 'i> {
        let doc = self.doc;
        self.node()
            .children
            .iter()
            .map(move |&id| Element { doc, id })
    }

    /// The first child element with tag `tag`.
    pub fn child(&self, tag: &str) -> Option<Element<'a, 'i>> {
        self.elements().find(|e| e.tag() == tag)
    }

    /// The first child element with tag `tag`, or an error naming this element.
    pub fn required(&self, tag: &str) -> Result<Element<'a, 'i>> {
        self.child(tag)
            .ok_or_else(|| Error::new(format!("{}: no <{tag}>", self)))
    }

    /// The text inside, trimmed ("" when empty).
    pub fn text(&self) -> &'a str {
        self.node().text.trim()
    }
}

/// "`Tag` `name` (line N)", for messages: formatting the element finds its line, so that only a
/// message written pays for it.
impl std::fmt::Display for Element<'_, '_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.name() {
            // A transform axis's function is always named `function`.
            "" | "function" => write!(f, "<{}> (line {})", self.tag(), self.line()),
            name => write!(f, "{} `{name}` (line {})", self.tag(), self.line()),
        }
    }
}

/// An element within another, for messages: "`inner` of `outer`".
#[derive(Clone, Copy)]
pub struct Within<'a, 'i>(pub Element<'a, 'i>, pub Element<'a, 'i>);

impl std::fmt::Display for Within<'_, '_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} of {}", self.0, self.1)
    }
}

/// The numbers of the child `tag` of `e`: exactly `count` of them if given.
pub fn numbers(e: &Element, tag: &str, count: Option<usize>) -> Result<Vec<f64>> {
    let child = e.required(tag)?;
    let values: Vec<f64> = child
        .text()
        .split_whitespace()
        .map(|t| {
            t.parse::<f64>().map_err(|_| {
                Error::new(format!("{}: <{tag}> holds `{t}`, which is not a number", e))
            })
        })
        .collect::<Result<_>>()?;
    if let Some(n) = count {
        if values.len() != n {
            return Err(Error::new(format!(
                "{}: <{tag}> must hold {n} numbers, not {}",
                e,
                values.len()
            )));
        }
    }
    if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
        return Err(Error::new(format!(
            "{}: <{tag}> holds {bad}, which is not finite",
            e
        )));
    }
    Ok(values)
}

/// Three numbers.
pub fn vec3(e: &Element, tag: &str) -> Result<[f64; 3]> {
    let v = numbers(e, tag, Some(3))?;
    Ok([v[0], v[1], v[2]])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elements_keep_their_line_and_text() {
        let text = "<A>\n  <B name=\"b&amp;c\">1 <!-- a note --> 2&#32;3</B>\n  \
                    <ForceSet><Muscle name=\"m\"><x>not read</x></Muscle></ForceSet>\n  \
                    <C::D/>\n</A>\n";
        let doc = Document::parse(text).unwrap();
        let a = Element::root(&doc);
        let tags: Vec<&str> = a.elements().map(|e| e.tag()).collect();
        assert_eq!(tags, ["B", "C::D"]);
        let b = a.required("B").unwrap();
        assert_eq!((b.name(), b.text(), b.line()), ("b&c", "1  2 3", 2));
        assert_eq!(b.to_string(), "B `b&c` (line 2)");
        assert_eq!(a.child("C::D").unwrap().line(), 4);
        let missing = a.required("E").err().unwrap().to_string();
        assert_eq!(missing, "<A> (line 1): no <E>");
    }

    #[test]
    fn a_malformed_document_names_its_line_and_column() {
        let bad = |text: &str| Document::parse(text).err().unwrap().to_string();
        assert!(
            bad("<A>\n<B></C>\n</A>").contains("at 2:"),
            "{}",
            bad("<A>\n<B></C>\n</A>")
        );
        assert_eq!(bad("<A>\n<B>"), "malformed XML: <B> is never closed at 2:4");
        assert_eq!(
            bad("<A/>\n<B/>"),
            "malformed XML: a second root element at 2:1"
        );
        assert!(bad("<A>&nope;</A>").contains("unknown entity at 1:4"));
    }
}
