//! A small element tree over quick-xml events that remembers the line each element starts on.
//!
//! SSD and SSV files are small, and the reader needs random access (a connection refers to a
//! component declared earlier, an annotation sits after the elements it configures), so the file
//! is turned into a tree first. Names are stored without their namespace prefix: the SSP files in
//! the wild use `ssd:`/`ssc:`/`ssv:` consistently, and tools disagree on the prefixes of their
//! own annotations, so matching local names is both simpler and more forgiving.

use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, XmlVersion};

use super::SspError;

/// One element: local name, attributes (qualified key, unescaped value), element children.
#[derive(Debug)]
pub(crate) struct Element {
    pub(crate) name: String,
    attributes: Vec<(String, String)>,
    pub(crate) children: Vec<Element>,
    /// 1-based line of the `<` that opens the element.
    pub(crate) line: usize,
}

/// Elements nested deeper than this are checked for well-formedness but not stored. The deepest
/// element the reader needs is `ssv:Real` inside an inline parameter set (depth 11); vendor
/// annotations can nest arbitrarily, and dropping a deep tree recursively could overflow the stack.
const MAX_STORED_DEPTH: usize = 24;

impl Element {
    /// The qualified names of its attributes, in document order.
    pub(crate) fn attribute_names(&self) -> impl Iterator<Item = &str> {
        self.attributes.iter().map(|(k, _)| k.as_str())
    }

    /// The value of attribute `key` (matched on the qualified name, e.g. `name` or `xmlns:ssd`).
    pub(crate) fn attr(&self, key: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The value of a required attribute, or an error naming the element and its line.
    pub(crate) fn required(&self, key: &str, file: &str) -> Result<&str, SspError> {
        self.attr(key).ok_or_else(|| {
            SspError::at(
                file,
                self.line,
                format!("<{}> lacks the required attribute `{key}`", self.name),
            )
        })
    }

    /// Element children with local name `name`, in document order.
    pub(crate) fn children_named<'a>(
        &'a self,
        name: &'a str,
    ) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// The first element child with local name `name`.
    pub(crate) fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    /// All descendants (depth first, document order) with local name `name`.
    pub(crate) fn descendants_named<'a>(&'a self, name: &'a str, out: &mut Vec<&'a Element>) {
        for child in &self.children {
            if child.name == name {
                out.push(child);
            }
            child.descendants_named(name, out);
        }
    }
}

/// Maps byte offsets to 1-based line numbers.
struct Lines {
    /// Byte offset at which each line starts.
    starts: Vec<usize>,
}

impl Lines {
    fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(
            text.bytes()
                .enumerate()
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i + 1),
        );
        Self { starts }
    }

    fn line(&self, offset: u64) -> usize {
        let offset = usize::try_from(offset).unwrap_or(usize::MAX);
        // `partition_point` counts the lines starting at or before `offset`, i.e. its line number.
        self.starts.partition_point(|&s| s <= offset)
    }
}

/// Parses `text` (the contents of `file`) and returns its root element.
pub(crate) fn parse(text: &str, file: &str) -> Result<Element, SspError> {
    let lines = Lines::new(text);
    let mut reader = Reader::from_str(text);
    reader.config_mut().check_end_names = true;
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    let mut skipped_depth = 0usize;
    loop {
        // Whitespace arrives as its own text event, so the position before `read_event` is the
        // `<` of the next markup.
        let line = lines.line(reader.buffer_position());
        let event = reader.read_event().map_err(|e| {
            SspError::at(
                file,
                lines.line(reader.error_position()),
                format!("malformed XML: {e}"),
            )
        })?;
        let finished = match event {
            Event::Start(_) if skipped_depth > 0 || stack.len() >= MAX_STORED_DEPTH => {
                skipped_depth += 1;
                None
            }
            Event::Empty(_) if skipped_depth > 0 || stack.len() >= MAX_STORED_DEPTH => None,
            Event::End(_) if skipped_depth > 0 => {
                skipped_depth -= 1;
                None
            }
            Event::Start(start) => {
                stack.push(element(&start, line, file)?);
                None
            }
            Event::Empty(start) => Some(element(&start, line, file)?),
            // `check_end_names` guarantees that the end tag closes the top of the stack.
            Event::End(_) => stack.pop(),
            Event::Eof => break,
            // Text, comments, CDATA, processing instructions and the declaration carry nothing
            // an SSD or SSV needs.
            _ => None,
        };
        if let Some(done) = finished {
            match stack.last_mut() {
                Some(parent) => parent.children.push(done),
                None if root.is_none() => root = Some(done),
                None => {
                    return Err(SspError::at(
                        file,
                        done.line,
                        format!("malformed XML: second root element <{}>", done.name),
                    ));
                }
            }
        }
    }
    if let Some(open) = stack.last() {
        return Err(SspError::at(
            file,
            lines.line(text.len() as u64),
            format!(
                "malformed XML: unexpected end of file, <{}> opened on line {} is not closed",
                open.name, open.line
            ),
        ));
    }
    root.ok_or_else(|| SspError::at(file, 1, "malformed XML: no root element".to_owned()))
}

fn element(start: &BytesStart<'_>, line: usize, file: &str) -> Result<Element, SspError> {
    let name = start.local_name().into_inner().to_owned();
    let mut attributes = Vec::new();
    for attribute in start.attributes() {
        let bad = |e: String| SspError::at(file, line, format!("malformed XML in <{name}>: {e}"));
        let attribute = attribute.map_err(|e| bad(e.to_string()))?;
        let value = attribute
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|e| bad(e.to_string()))?;
        let key = attribute.key.into_inner().to_owned();
        attributes.push((key, value.into_owned()));
    }
    Ok(Element {
        name,
        attributes,
        children: Vec::new(),
        line,
    })
}

#[cfg(test)]
mod tests {
    use super::parse;

    #[test]
    fn lines_and_local_names() {
        let text = "<?xml version=\"1.0\"?>\n<a:root x=\"1 &amp; 2\">\n  <b:child/>\n\n  <c>\n  </c>\n</a:root>\n";
        let root = parse(text, "t.xml").expect("valid");
        assert_eq!(root.name, "root");
        assert_eq!(root.line, 2);
        assert_eq!(root.attr("x"), Some("1 & 2"));
        assert_eq!(root.children.len(), 2);
        assert_eq!(
            (root.children[0].name.as_str(), root.children[0].line),
            ("child", 3)
        );
        assert_eq!(
            (root.children[1].name.as_str(), root.children[1].line),
            ("c", 5)
        );
    }

    #[test]
    fn malformed_reports_line() {
        let text = "<root>\n  <a>\n  </b>\n</root>\n";
        let err = parse(text, "t.xml").expect_err("mismatched end tag");
        assert_eq!(err.origin.line, 3, "{err}");
        let err = parse("<root>\n<a>\n", "t.xml").expect_err("unclosed");
        assert!(err.message.contains("not closed"), "{err}");
    }
}
