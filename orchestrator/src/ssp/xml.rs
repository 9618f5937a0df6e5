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
    /// A line ends at `\n`, `\r\n` or a lone `\r`, as XML normalizes all three.
    fn new(text: &str) -> Self {
        let bytes = text.as_bytes();
        let mut starts = vec![0];
        starts.extend(
            bytes
                .iter()
                .enumerate()
                .filter(|&(i, &b)| b == b'\n' || (b == b'\r' && bytes.get(i + 1) != Some(&b'\n')))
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
    // quick-xml skips a byte-order mark without counting it in its positions; without it, the
    // positions are offsets into the rest, which the lines are counted in.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let lines = Lines::new(text);
    if let Some(bad) = model_description::forbidden_xml_char(text) {
        return Err(SspError::at(
            file,
            lines.line(bad.offset as u64),
            format!("malformed XML: {bad}"),
        ));
    }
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
            // Text outside the root element is not XML; inside, it carries nothing an SSD or
            // SSV needs.
            Event::Text(text) if stack.is_empty() && skipped_depth == 0 => {
                let raw = text.into_inner();
                match model_description::text_outside_root(&raw, root.is_some()) {
                    None => None,
                    Some((at, message)) => {
                        let at = reader.buffer_position() - (raw.len() - at) as u64;
                        return Err(SspError::at(
                            file,
                            lines.line(at),
                            format!("malformed XML: {message}"),
                        ));
                    }
                }
            }
            Event::CData(_) if stack.is_empty() && skipped_depth == 0 => {
                return Err(SspError::at(
                    file,
                    line,
                    "malformed XML: CDATA outside the root element".to_owned(),
                ));
            }
            // Comments, CDATA inside elements, processing instructions and the declaration
            // carry nothing an SSD or SSV needs.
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
        // The text has no raw forbidden characters (checked first), so this one was written
        // as a character reference.
        if let Some(c) = model_description::forbidden_xml_char(&value) {
            return Err(bad(format!(
                "{key}: {c}, not even as a character reference"
            )));
        }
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
    fn lines_after_a_byte_order_mark_and_with_any_line_end() {
        for end in ["\n", "\r\n", "\r"] {
            for bom in ["", "\u{feff}"] {
                let text = format!("{bom}<root>{end}<a/>{end}  <b>{end}</b>{end}</root>{end}");
                let root = parse(&text, "t.xml").expect("parse");
                assert_eq!(root.line, 1, "{end:?} {bom:?}");
                assert_eq!(root.children[0].line, 2, "{end:?} {bom:?}");
                assert_eq!(root.children[1].line, 3, "{end:?} {bom:?}");
                let bad = format!("{bom}<root>{end}<a>{end}</b>{end}</root>{end}");
                let err = parse(&bad, "t.xml").expect_err("mismatched");
                assert_eq!(err.origin.line, 3, "{end:?} {bom:?}: {err}");
            }
        }
    }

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

    /// Text outside the root element is not XML; it had been read past without a word.
    #[test]
    fn text_outside_the_root_is_refused_with_its_line() {
        let err = parse("<root/>\n\nleftover\n", "t.ssd").expect_err("text after");
        assert_eq!(err.origin.line, 3, "{err}");
        assert!(err.message.contains("text after the root element"), "{err}");
        let err = parse("x<root/>", "t.ssd").expect_err("text before");
        assert!(
            err.message.contains("text before the root element"),
            "{err}"
        );
        let err = parse("<root/><![CDATA[x]]>", "t.ssd").expect_err("CDATA after");
        assert!(err.message.contains("CDATA outside"), "{err}");
        parse(
            "\n<!-- c -->\n<root>text <![CDATA[x]]></root>\n \n",
            "t.ssd",
        )
        .expect("whitespace");
    }

    /// XML 1.0 forbids control characters but tab, line feed and carriage return, raw and as
    /// character references; they had reached component and connector names.
    #[test]
    fn characters_xml_forbids_are_refused_with_their_line() {
        for bad in ["a\0b", "a\u{1}b", "a&#27;b", "a&#1;b", "a&#xFFFE;b"] {
            let text = format!("<root>\n<c name=\"{bad}\"/>\n</root>\n");
            let err = parse(&text, "t.ssd").expect_err(bad);
            assert_eq!(err.origin.line, 2, "{bad:?}: {err}");
            assert!(err.message.contains("not allowed in XML"), "{bad:?}: {err}");
        }
        let err = parse("<root>\n\n<Co\0mponent/></root>", "t.ssd").expect_err("NUL in a name");
        assert_eq!(err.origin.line, 3, "{err}");
        let root = parse("<root name=\"a&#9;&#x10000;b\"/>", "t.ssd").expect("allowed");
        assert_eq!(root.attr("name"), Some("a\t\u{10000}b"));
    }
}
