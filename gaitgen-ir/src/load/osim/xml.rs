//! The OpenSim document as elements that know their line, for errors that point into the file.
//!
//! OpenSim writes element names such as `HuntCrossleyForce::ContactParametersSet`, which are not
//! names an XML parser that resolves namespaces accepts. The text is parsed with every `::` in
//! an element name replaced by `__` (the same length, so that lines and columns are the file's);
//! no element the compiler reads has such a name.

use crate::error::{Error, Result};

/// The document's text made parseable (see the module's documentation): `::` in the name after
/// each `<` or `</` becomes `__`.
pub fn sanitised(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        out.push(b[i]);
        i += 1;
        if b[i - 1] != b'<' {
            continue;
        }
        if b.get(i) == Some(&b'/') {
            out.push(b'/');
            i += 1;
        }
        while i < b.len() && !(b[i].is_ascii_whitespace() || b[i] == b'>' || b[i] == b'/') {
            if b[i] == b':' && b.get(i + 1) == Some(&b':') {
                out.extend_from_slice(b"__");
                i += 2;
            } else {
                out.push(b[i]);
                i += 1;
            }
        }
    }
    String::from_utf8(out).expect("only ASCII bytes are replaced, by ASCII bytes")
}

/// An element of the document.
#[derive(Clone, Copy)]
pub struct Element<'a, 'i> {
    node: roxmltree::Node<'a, 'i>,
}

impl<'a, 'i> Element<'a, 'i> {
    /// The document's root element.
    pub fn root(doc: &'a roxmltree::Document<'i>) -> Self {
        Element {
            node: doc.root_element(),
        }
    }

    /// The tag.
    pub fn tag(&self) -> &'a str {
        self.node.tag_name().name()
    }

    /// The `name` attribute, or "".
    pub fn name(&self) -> &'a str {
        self.node.attribute("name").unwrap_or("")
    }

    /// The line the element starts on.
    pub fn line(&self) -> u32 {
        self.node
            .document()
            .text_pos_at(self.node.range().start)
            .row
    }

    /// "`Tag` `name` (line N)", for messages.
    pub fn describe(&self) -> String {
        match self.name() {
            // A transform axis's function is always named `function`.
            "" | "function" => format!("<{}> (line {})", self.tag(), self.line()),
            name => format!("{} `{name}` (line {})", self.tag(), self.line()),
        }
    }

    /// The child elements, in order.
    pub fn elements(&self) -> impl Iterator<Item = Element<'a, 'i>> {
        self.node
            .children()
            .filter(|n| n.is_element())
            .map(|node| Element { node })
    }

    /// The first child element with tag `tag`.
    pub fn child(&self, tag: &str) -> Option<Element<'a, 'i>> {
        self.elements().find(|e| e.tag() == tag)
    }

    /// The first child element with tag `tag`, or an error naming this element.
    pub fn required(&self, tag: &str) -> Result<Element<'a, 'i>> {
        self.child(tag)
            .ok_or_else(|| Error::new(format!("{}: no <{tag}>", self.describe())))
    }

    /// The text inside, trimmed ("" when empty).
    pub fn text(&self) -> &'a str {
        self.node.text().unwrap_or("").trim()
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
                Error::new(format!(
                    "{}: <{tag}> holds `{t}`, which is not a number",
                    e.describe()
                ))
            })
        })
        .collect::<Result<_>>()?;
    if let Some(n) = count {
        if values.len() != n {
            return Err(Error::new(format!(
                "{}: <{tag}> must hold {n} numbers, not {}",
                e.describe(),
                values.len()
            )));
        }
    }
    if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
        return Err(Error::new(format!(
            "{}: <{tag}> holds {bad}, which is not finite",
            e.describe()
        )));
    }
    Ok(values)
}

/// Three numbers.
pub fn vec3(e: &Element, tag: &str) -> Result<[f64; 3]> {
    let v = numbers(e, tag, Some(3))?;
    Ok([v[0], v[1], v[2]])
}
