//! Lenient reader. The XML is first turned into a small element tree that remembers where each
//! element starts, then the tree is converted into the data model. Unknown elements and
//! attributes (VendorAnnotations, Annotations, SourceFiles, ME-only attributes, ...) are ignored;
//! malformed XML and unconvertible values are errors that name the line and column.

use std::str::FromStr;

use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, XmlVersion};

use crate::error::{BOM, LineIndex, LocatedProblem, ParseError, ParseErrorKind};
use crate::types::{
    BaseUnit, Category, CoSimulation, DefaultExperiment, DisplayUnit, EnumItem, ModelDescription,
    ModelExchange, ModelStructure, ScalarVariable, SimpleType, SimpleTypeKind, Unit, Unknown,
    VariableValue,
};
use crate::validate::{Severity, Subject};

/// One element with its attributes (unescaped, normalised) and its element children.
pub(crate) struct Element {
    pub(crate) name: String,
    pub(crate) attributes: Vec<(String, String)>,
    pub(crate) children: Vec<Element>,
    /// Byte offset of the `<` that opens the element.
    pub(crate) pos: usize,
}

/// Deepest element the data model needs: fmiModelDescription/TypeDefinitions/SimpleType/Enumeration/Item.
const MAX_STORED_DEPTH: usize = 5;

/// A character XML 1.0 forbids (§2.2, production `Char`: only #x9, #xA, #xD, #x20-#xD7FF,
/// #xE000-#xFFFD and #x10000-#x10FFFF), found in a text. quick-xml passes such characters
/// through, raw and as character references, into names and values, where a control character
/// reaches terminals and CSV headers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ForbiddenChar {
    /// Byte offset of the character in the text searched.
    pub offset: usize,
    /// The character.
    pub char: char,
}

impl std::fmt::Display for ForbiddenChar {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "character U+{:04X} is not allowed in XML 1.0 (§2.2 Char)",
            u32::from(self.char)
        )
    }
}

/// The first character of `text` that XML 1.0 forbids. Run on a whole document it finds the raw
/// ones; run on an unescaped attribute value of a document without raw ones, it finds those
/// written as character references (`&#1;`), which only the unescaped value shows.
pub fn forbidden_xml_char(text: &str) -> Option<ForbiddenChar> {
    // Surrogates cannot occur in a `str`, so below #x20 and the two non-characters are all.
    text.char_indices()
        .find(|&(_, c)| {
            (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || matches!(c, '\u{FFFE}' | '\u{FFFF}')
        })
        .map(|(offset, char)| ForbiddenChar { offset, char })
}

/// Text found outside the root element that is not whitespace, which XML does not allow there:
/// the offset in `raw` of its first other byte, and what to say (`after_root`: the root element
/// was read already). `None` for whitespace. Shared with the SSP reader's tree builder.
pub fn text_outside_root(raw: &str, after_root: bool) -> Option<(usize, String)> {
    let at = raw.len() - raw.trim_ascii_start().len();
    (at < raw.len()).then(|| {
        let side = if after_root { "after" } else { "before" };
        (at, format!("text {side} the root element"))
    })
}

/// Parses `xml` into an element tree and returns the root element.
pub(crate) fn parse_tree(xml: &str) -> Result<Element, ParseError> {
    if let Some(bad) = forbidden_xml_char(xml) {
        return Err(ParseError::at(
            xml,
            bad.offset,
            ParseErrorKind::Xml(bad.to_string()),
        ));
    }
    // quick-xml skips a byte order mark without counting it in its positions, which put every
    // position three bytes early (an element in columns 1-3 on the line before). So the mark is
    // skipped here and its length added to each position: they are all offsets into `xml`.
    let bom = if xml.starts_with(BOM) {
        BOM.len_utf8()
    } else {
        0
    };
    let in_xml = |pos: u64| offset(pos).saturating_add(bom);
    let mut reader = Reader::from_str(&xml[bom..]);
    // Whitespace text is delivered as separate events (and ignored), so the position before each
    // `read_event` is exactly where the next markup starts.
    reader.config_mut().check_end_names = true;
    let xml_error = |reader: &Reader<&[u8]>, e: quick_xml::Error| {
        ParseError::at(
            xml,
            in_xml(reader.error_position()),
            ParseErrorKind::Xml(e.to_string()),
        )
    };
    let mut stack: Vec<Element> = Vec::new();
    let mut root: Option<Element> = None;
    // Elements nested deeper than anything modelled (vendor annotations) are checked for
    // well-formedness by quick-xml but not stored; this bounds memory and the recursion depth
    // of dropping the tree.
    let mut skipped_depth = 0usize;
    loop {
        let pos = in_xml(reader.buffer_position());
        let event = reader.read_event().map_err(|e| xml_error(&reader, e))?;
        let finished = match event {
            Event::Start(_) if stack.len() >= MAX_STORED_DEPTH => {
                skipped_depth += 1;
                None
            }
            Event::Empty(_) if stack.len() >= MAX_STORED_DEPTH => None,
            Event::End(_) if skipped_depth > 0 => {
                skipped_depth -= 1;
                None
            }
            Event::Start(start) => {
                stack.push(element(xml, &start, pos)?);
                None
            }
            Event::Empty(start) => Some(element(xml, &start, pos)?),
            // `check_end_names` guarantees the end tag matches the top of the stack.
            Event::End(_) => stack.pop(),
            Event::Eof => break,
            // Text outside the root element is not XML (a document is one element with
            // markup around it); inside, it carries nothing modelDescription.xml needs.
            Event::Text(text) if stack.is_empty() && skipped_depth == 0 => {
                match text_outside_root(&text.into_inner(), root.is_some()) {
                    None => None,
                    Some((at, message)) => {
                        return Err(ParseError::at(xml, pos + at, ParseErrorKind::Xml(message)));
                    }
                }
            }
            Event::CData(_) if stack.is_empty() && skipped_depth == 0 => {
                return Err(ParseError::at(
                    xml,
                    pos,
                    ParseErrorKind::Xml("CDATA outside the root element".to_owned()),
                ));
            }
            // Comments, processing instructions, the declaration and entity references carry
            // nothing modelDescription.xml needs.
            _ => None,
        };
        if let Some(done) = finished {
            match stack.last_mut() {
                Some(parent) => parent.children.push(done),
                None if root.is_none() => root = Some(done),
                None => {
                    return Err(ParseError::at(
                        xml,
                        done.pos,
                        ParseErrorKind::Xml(format!("second root element <{}>", done.name)),
                    ));
                }
            }
        }
    }
    if let Some(open) = stack.last() {
        return Err(ParseError::at(
            xml,
            xml.len(),
            ParseErrorKind::Xml(format!(
                "unexpected end of document: <{}> opened at {} is not closed",
                open.name,
                position_text(xml, open.pos)
            )),
        ));
    }
    root.ok_or_else(|| {
        ParseError::at(
            xml,
            xml.len(),
            ParseErrorKind::Xml("document has no root element".to_owned()),
        )
    })
}

fn offset(pos: u64) -> usize {
    usize::try_from(pos).unwrap_or(usize::MAX)
}

fn position_text(xml: &str, pos: usize) -> String {
    let (line, column) = crate::error::line_column(xml, pos);
    format!("line {line}, column {column}")
}

fn element(xml: &str, start: &BytesStart<'_>, pos: usize) -> Result<Element, ParseError> {
    let name = start.local_name().into_inner().to_owned();
    let mut attributes = Vec::new();
    for attribute in start.attributes() {
        let bad =
            |e: String| ParseError::at(xml, pos, ParseErrorKind::Xml(format!("in <{name}>: {e}")));
        let attribute = attribute.map_err(|e| bad(e.to_string()))?;
        let value = attribute
            .normalized_value(XmlVersion::Implicit1_0)
            .map_err(|e| bad(e.to_string()))?;
        let key = attribute.key.into_inner().to_owned();
        // The document has no raw forbidden characters (checked first), so this one was
        // written as a character reference.
        if let Some(c) = forbidden_xml_char(&value) {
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
        pos,
    })
}

/// Typed access to one element's attributes, producing located errors.
pub(crate) struct Node<'x, 'e> {
    pub(crate) xml: &'x str,
    pub(crate) element: &'e Element,
}

impl<'x, 'e> Node<'x, 'e> {
    pub(crate) fn error(&self, kind: ParseErrorKind) -> ParseError {
        ParseError::at(self.xml, self.element.pos, kind)
    }

    pub(crate) fn children(&self) -> impl Iterator<Item = Node<'x, 'e>> + '_ {
        self.element.children.iter().map(|element| Node {
            xml: self.xml,
            element,
        })
    }

    pub(crate) fn children_named(
        &self,
        name: &'static str,
    ) -> impl Iterator<Item = Node<'x, 'e>> + '_ {
        self.children().filter(move |c| c.element.name == name)
    }

    pub(crate) fn child(&self, name: &'static str) -> Option<Node<'x, 'e>> {
        self.children_named(name).next()
    }

    pub(crate) fn name(&self) -> &'e str {
        &self.element.name
    }

    pub(crate) fn text(&self, attribute: &str) -> Option<&'e str> {
        self.element
            .attributes
            .iter()
            .find(|(k, _)| k == attribute)
            .map(|(_, v)| v.as_str())
    }

    pub(crate) fn string(&self, attribute: &str) -> Option<String> {
        self.text(attribute).map(str::to_owned)
    }

    pub(crate) fn missing_attribute(&self, attribute: &str) -> ParseError {
        self.error(ParseErrorKind::MissingAttribute {
            element: self.element.name.clone(),
            attribute: attribute.to_owned(),
        })
    }

    pub(crate) fn required_string(&self, attribute: &str) -> Result<String, ParseError> {
        self.string(attribute)
            .ok_or_else(|| self.missing_attribute(attribute))
    }

    pub(crate) fn invalid(&self, attribute: &str, value: &str, expected: &str) -> ParseError {
        self.error(ParseErrorKind::InvalidAttribute {
            element: self.element.name.clone(),
            attribute: attribute.to_owned(),
            value: value.to_owned(),
            expected: expected.to_owned(),
        })
    }

    /// Parses an optional attribute with `FromStr` after trimming XML whitespace.
    pub(crate) fn parsed<T: FromStr>(
        &self,
        attribute: &str,
        expected: &str,
    ) -> Result<Option<T>, ParseError> {
        match self.text(attribute) {
            None => Ok(None),
            Some(raw) => raw
                .trim()
                .parse()
                .map(Some)
                .map_err(|_| self.invalid(attribute, raw, expected)),
        }
    }

    pub(crate) fn f64(&self, attribute: &str) -> Result<Option<f64>, ParseError> {
        self.parsed(attribute, "xs:double")
    }

    pub(crate) fn i32(&self, attribute: &str) -> Result<Option<i32>, ParseError> {
        self.parsed(attribute, "xs:int")
    }

    pub(crate) fn u32(&self, attribute: &str) -> Result<Option<u32>, ParseError> {
        self.parsed(attribute, "xs:unsignedInt")
    }

    pub(crate) fn required_i32(&self, attribute: &str) -> Result<i32, ParseError> {
        self.i32(attribute)?
            .ok_or_else(|| self.missing_attribute(attribute))
    }

    pub(crate) fn required_u32(&self, attribute: &str) -> Result<u32, ParseError> {
        self.u32(attribute)?
            .ok_or_else(|| self.missing_attribute(attribute))
    }

    /// xs:boolean accepts `true`, `false`, `1` and `0`.
    pub(crate) fn bool(&self, attribute: &str) -> Result<Option<bool>, ParseError> {
        match self.text(attribute).map(|raw| (raw, raw.trim())) {
            None => Ok(None),
            Some((_, "true" | "1")) => Ok(Some(true)),
            Some((_, "false" | "0")) => Ok(Some(false)),
            Some((raw, _)) => Err(self.invalid(attribute, raw, "xs:boolean")),
        }
    }

    pub(crate) fn flag(&self, attribute: &str) -> Result<bool, ParseError> {
        Ok(self.bool(attribute)?.unwrap_or(false))
    }

    /// An enumeration keyword such as `causality`.
    pub(crate) fn keyword<T: FromStr>(
        &self,
        attribute: &str,
        what: &str,
    ) -> Result<Option<T>, ParseError> {
        self.parsed(attribute, what)
    }

    /// The one type element (`Real`, `Integer`, …) of a `SimpleType` or `ScalarVariable`. A
    /// second one is an error: which of them the FMU means cannot be told.
    fn type_child(&self) -> Result<Node<'x, 'e>, ParseError> {
        let mut types = self
            .children()
            .filter(|c| TYPE_CHOICE.split('|').any(|k| k == c.name()));
        let first = types.next().ok_or_else(|| {
            self.error(ParseErrorKind::MissingElement {
                parent: self.element.name.clone(),
                child: TYPE_CHOICE.to_owned(),
            })
        })?;
        if let Some(second) = types.next() {
            return Err(second.error(ParseErrorKind::Schema(format!(
                "<{}> has a second type element <{}> after <{}>; the schema allows one",
                self.element.name,
                second.name(),
                first.name()
            ))));
        }
        Ok(first)
    }

    /// Refuses a second child of each of `names`: the readers take the first (`child`), and a
    /// second `<ModelVariables>` would otherwise be ignored without a word.
    pub(crate) fn at_most_once(&self, names: &[&str]) -> Result<(), ParseError> {
        for (i, child) in self.element.children.iter().enumerate() {
            if names.contains(&child.name.as_str())
                && self.element.children[..i]
                    .iter()
                    .any(|c| c.name == child.name)
            {
                return Err(ParseError::at(
                    self.xml,
                    child.pos,
                    ParseErrorKind::Schema(format!(
                        "<{}> is given a second time in <{}>; the schema allows one",
                        child.name, self.element.name
                    )),
                ));
            }
        }
        Ok(())
    }

    /// A whitespace-separated list attribute.
    pub(crate) fn list<T: FromStr>(
        &self,
        attribute: &str,
        expected: &str,
    ) -> Result<Option<Vec<T>>, ParseError> {
        match self.text(attribute) {
            None => Ok(None),
            Some(raw) => raw
                .split_whitespace()
                .map(|item| {
                    item.parse()
                        .map_err(|_| self.invalid(attribute, raw, expected))
                })
                .collect::<Result<Vec<T>, _>>()
                .map(Some),
        }
    }
}

/// Byte offsets of the elements a [`Subject`] can name, found the same way the reader finds
/// the elements (first child of a name, items of a list in order).
struct SourceMap {
    root: usize,
    children: Vec<(String, usize)>,
    units: Vec<usize>,
    types: Vec<usize>,
    variables: Vec<usize>,
    /// `ModelStructure` list name, its position, and the positions of its `Unknown`s.
    lists: Vec<(&'static str, usize, Vec<usize>)>,
}

impl SourceMap {
    fn new(root: &Node<'_, '_>) -> Self {
        let positions = |list: &'static str, item: &'static str| -> Vec<usize> {
            root.child(list)
                .map(|l| l.children_named(item).map(|n| n.element.pos).collect())
                .unwrap_or_default()
        };
        let mut children: Vec<(String, usize)> = Vec::new();
        for c in root.children() {
            if !children.iter().any(|(name, _)| name == c.name()) {
                children.push((c.name().to_owned(), c.element.pos));
            }
        }
        let lists = match root.child("ModelStructure") {
            None => Vec::new(),
            Some(ms) => ["Outputs", "Derivatives", "InitialUnknowns"]
                .into_iter()
                .filter_map(|name| {
                    let list = ms.child(name)?;
                    let unknowns = list
                        .children_named("Unknown")
                        .map(|u| u.element.pos)
                        .collect();
                    Some((name, list.element.pos, unknowns))
                })
                .collect(),
        };
        Self {
            root: root.element.pos,
            children,
            units: positions("UnitDefinitions", "Unit"),
            types: positions("TypeDefinitions", "SimpleType"),
            variables: positions("ModelVariables", "ScalarVariable"),
            lists,
        }
    }

    /// Where `subject` starts; the nearest enclosing element if it is not in the file.
    fn position(&self, subject: Subject) -> usize {
        let child = |name: &str| {
            self.children
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, pos)| *pos)
        };
        let list = |name: &str| self.lists.iter().find(|(n, _, _)| *n == name);
        let found = match subject {
            Subject::Root => None,
            Subject::Child(name) => child(name),
            Subject::Unit(i) => self
                .units
                .get(i)
                .copied()
                .or_else(|| child("UnitDefinitions")),
            Subject::Type(i) => self
                .types
                .get(i)
                .copied()
                .or_else(|| child("TypeDefinitions")),
            Subject::Variable(i) => self
                .variables
                .get(i)
                .copied()
                .or_else(|| child("ModelVariables")),
            Subject::List(name) => list(name).map(|(_, pos, _)| *pos),
            Subject::Unknown(name, i) => {
                list(name).map(|(_, pos, unknowns)| unknowns.get(i).copied().unwrap_or(*pos))
            }
        };
        found
            .or_else(|| match subject {
                Subject::List(_) | Subject::Unknown(..) => child("ModelStructure"),
                _ => None,
            })
            .unwrap_or(self.root)
    }
}

impl ModelDescription {
    /// Reads modelDescription.xml text and refuses it if it breaks a rule of the standard that a
    /// master cannot work around: every [`Severity::Error`] problem of
    /// [`ModelDescription::validate`] (duplicate names, forbidden aliases, illegal
    /// causality/variability/initial, missing or forbidden start values, `min > max`,
    /// ModelStructure indices out of range, `fmiVersion` other than exactly `"2.0"`, ...). The
    /// error is [`ParseErrorKind::Invalid`] with the line and column of each offending element and
    /// the FMI 2.0 section of each rule; warnings do not refuse the file. A `DefaultExperiment`
    /// `stepSize` that is not positive is only a warning and is left out of the result (it is a
    /// default, so a master takes the step from elsewhere or reports that there is none).
    pub fn from_xml_checked(xml: &str) -> Result<Self, ParseError> {
        Self::from_xml_checked_with_warnings(xml).map(|(md, _)| md)
    }

    /// [`ModelDescription::from_xml_checked`], with the warnings it does not refuse the file
    /// for, located and in file order: what a master shows its user about an FMU it runs.
    pub fn from_xml_checked_with_warnings(
        xml: &str,
    ) -> Result<(Self, Vec<LocatedProblem>), ParseError> {
        let (mut md, map) = read(xml)?;
        let lines = LineIndex::new(xml);
        let (mut errors, mut warnings): (Vec<LocatedProblem>, Vec<LocatedProblem>) = md
            .findings()
            .into_iter()
            .map(|(problem, subject)| {
                let (line, column) = lines.position(map.position(subject));
                LocatedProblem {
                    line,
                    column,
                    problem,
                }
            })
            .partition(|p| p.problem.severity == Severity::Error);
        errors.sort_by_key(|e| (e.line, e.column));
        warnings.sort_by_key(|w| (w.line, w.column));
        if let Some(d) = &mut md.default_experiment {
            d.ignore_non_positive_step();
        }
        match errors.first() {
            None => Ok((md, warnings)),
            Some(first) => Err(ParseError {
                line: first.line,
                column: first.column,
                kind: ParseErrorKind::Invalid(errors),
            }),
        }
    }

    /// Reads modelDescription.xml text.
    ///
    /// Lenient about content this crate does not model (it is skipped), strict about what it
    /// does model: a bad `causality` or a non-numeric `start` is an error located at its
    /// element. `fmiVersion` other than 2.x gives [`ParseErrorKind::UnsupportedVersion`].
    /// Schema rules beyond that are checked by [`ModelDescription::validate`].
    pub fn from_xml(xml: &str) -> Result<Self, ParseError> {
        read(xml).map(|(md, _)| md)
    }
}

/// The reader behind both entry points: the description and where its elements are.
fn read(xml: &str) -> Result<(ModelDescription, SourceMap), ParseError> {
    let tree = parse_tree(xml)?;
    let root = Node {
        xml,
        element: &tree,
    };
    if root.name() != "fmiModelDescription" {
        return Err(root.error(ParseErrorKind::UnexpectedRoot(root.name().to_owned())));
    }
    let fmi_version = root.required_string("fmiVersion")?;
    if !(fmi_version == "2.0" || fmi_version.starts_with("2.0.")) {
        return Err(root.error(ParseErrorKind::UnsupportedVersion(fmi_version)));
    }
    root.at_most_once(&[
        "ModelExchange",
        "CoSimulation",
        "UnitDefinitions",
        "TypeDefinitions",
        "LogCategories",
        "DefaultExperiment",
        "VendorAnnotations",
        "ModelVariables",
        "ModelStructure",
    ])?;
    let md = ModelDescription {
        fmi_version,
        model_name: root.required_string("modelName")?,
        guid: root.required_string("guid")?,
        description: root.string("description"),
        author: root.string("author"),
        version: root.string("version"),
        copyright: root.string("copyright"),
        license: root.string("license"),
        generation_tool: root.string("generationTool"),
        generation_date_and_time: root.string("generationDateAndTime"),
        variable_naming_convention: root.string("variableNamingConvention"),
        model_exchange: root
            .child("ModelExchange")
            .map(|me| {
                me.required_string("modelIdentifier")
                    .map(|model_identifier| ModelExchange { model_identifier })
            })
            .transpose()?,
        co_simulation: root
            .child("CoSimulation")
            .map(|cs| co_simulation(&cs))
            .transpose()?,
        unit_definitions: list_of(&root, "UnitDefinitions", "Unit", unit)?,
        type_definitions: list_of(&root, "TypeDefinitions", "SimpleType", simple_type)?,
        log_categories: list_of(&root, "LogCategories", "Category", category)?,
        default_experiment: root
            .child("DefaultExperiment")
            .map(|d| default_experiment(&d))
            .transpose()?,
        model_variables: list_of(&root, "ModelVariables", "ScalarVariable", scalar_variable)?,
        model_structure: match root.child("ModelStructure") {
            Some(ms) => model_structure(&ms)?,
            None => ModelStructure::default(),
        },
    };
    Ok((md, SourceMap::new(&root)))
}

/// Converts every `<item>` inside the (optional) `<list>` child of `parent`.
pub(crate) fn list_of<T>(
    parent: &Node<'_, '_>,
    list: &'static str,
    item: &'static str,
    convert: impl Fn(&Node<'_, '_>) -> Result<T, ParseError>,
) -> Result<Vec<T>, ParseError> {
    match parent.child(list) {
        None => Ok(Vec::new()),
        Some(list) => list.children_named(item).map(|n| convert(&n)).collect(),
    }
}

fn co_simulation(n: &Node<'_, '_>) -> Result<CoSimulation, ParseError> {
    Ok(CoSimulation {
        model_identifier: n.required_string("modelIdentifier")?,
        needs_execution_tool: n.flag("needsExecutionTool")?,
        can_handle_variable_communication_step_size: n
            .flag("canHandleVariableCommunicationStepSize")?,
        can_interpolate_inputs: n.flag("canInterpolateInputs")?,
        max_output_derivative_order: n.u32("maxOutputDerivativeOrder")?.unwrap_or(0),
        can_run_asynchronuously: n.flag("canRunAsynchronuously")?,
        can_be_instantiated_only_once_per_process: n.flag("canBeInstantiatedOnlyOncePerProcess")?,
        can_not_use_memory_management_functions: n.flag("canNotUseMemoryManagementFunctions")?,
        can_get_and_set_fmu_state: n.flag("canGetAndSetFMUstate")?,
        can_serialize_fmu_state: n.flag("canSerializeFMUstate")?,
        provides_directional_derivative: n.flag("providesDirectionalDerivative")?,
    })
}

pub(crate) fn unit(n: &Node<'_, '_>) -> Result<Unit, ParseError> {
    let base_unit = match n.child("BaseUnit") {
        None => None,
        Some(b) => Some(BaseUnit {
            kg: b.i32("kg")?.unwrap_or(0),
            m: b.i32("m")?.unwrap_or(0),
            s: b.i32("s")?.unwrap_or(0),
            a: b.i32("A")?.unwrap_or(0),
            k: b.i32("K")?.unwrap_or(0),
            mol: b.i32("mol")?.unwrap_or(0),
            cd: b.i32("cd")?.unwrap_or(0),
            rad: b.i32("rad")?.unwrap_or(0),
            factor: b.f64("factor")?.unwrap_or(1.0),
            offset: b.f64("offset")?.unwrap_or(0.0),
        }),
    };
    let display_units = n
        .children_named("DisplayUnit")
        .map(|d| {
            Ok(DisplayUnit {
                name: d.required_string("name")?,
                factor: d.f64("factor")?.unwrap_or(1.0),
                offset: d.f64("offset")?.unwrap_or(0.0),
                inverse: d.bool("inverse")?.unwrap_or(false),
            })
        })
        .collect::<Result<_, ParseError>>()?;
    Ok(Unit {
        name: n.required_string("name")?,
        base_unit,
        display_units,
    })
}

const TYPE_CHOICE: &str = "Real|Integer|Boolean|String|Enumeration";

fn simple_type(n: &Node<'_, '_>) -> Result<SimpleType, ParseError> {
    let name = n.required_string("name")?;
    let t = n.type_child()?;
    let kind = match t.name() {
        "Real" => SimpleTypeKind::Real {
            quantity: t.string("quantity"),
            unit: t.string("unit"),
            display_unit: t.string("displayUnit"),
            min: t.f64("min")?,
            max: t.f64("max")?,
            nominal: t.f64("nominal")?,
        },
        "Integer" => SimpleTypeKind::Integer {
            min: t.i32("min")?,
            max: t.i32("max")?,
        },
        "Boolean" => SimpleTypeKind::Boolean,
        "String" => SimpleTypeKind::String,
        _ => SimpleTypeKind::Enumeration {
            items: t
                .children_named("Item")
                .map(|item| {
                    Ok(EnumItem {
                        name: item.required_string("name")?,
                        value: item.required_i32("value")?,
                        description: item.string("description"),
                    })
                })
                .collect::<Result<_, ParseError>>()?,
        },
    };
    Ok(SimpleType {
        name,
        description: n.string("description"),
        kind,
    })
}

pub(crate) fn category(n: &Node<'_, '_>) -> Result<Category, ParseError> {
    Ok(Category {
        name: n.required_string("name")?,
        description: n.string("description"),
    })
}

pub(crate) fn default_experiment(n: &Node<'_, '_>) -> Result<DefaultExperiment, ParseError> {
    Ok(DefaultExperiment {
        start_time: n.f64("startTime")?,
        stop_time: n.f64("stopTime")?,
        tolerance: n.f64("tolerance")?,
        step_size: n.f64("stepSize")?,
    })
}

fn scalar_variable(n: &Node<'_, '_>) -> Result<ScalarVariable, ParseError> {
    let name = n.required_string("name")?;
    let t = n.type_child()?;
    let value = match t.name() {
        "Real" => VariableValue::Real {
            declared_type: t.string("declaredType"),
            quantity: t.string("quantity"),
            unit: t.string("unit"),
            display_unit: t.string("displayUnit"),
            min: t.f64("min")?,
            max: t.f64("max")?,
            nominal: t.f64("nominal")?,
            start: t.f64("start")?,
            derivative: t.u32("derivative")?,
        },
        "Integer" => VariableValue::Integer {
            declared_type: t.string("declaredType"),
            min: t.i32("min")?,
            max: t.i32("max")?,
            start: t.i32("start")?,
        },
        "Boolean" => VariableValue::Boolean {
            declared_type: t.string("declaredType"),
            start: t.bool("start")?,
        },
        "String" => VariableValue::String {
            declared_type: t.string("declaredType"),
            start: t.string("start"),
        },
        _ => VariableValue::Enumeration {
            declared_type: t.required_string("declaredType")?,
            min: t.i32("min")?,
            max: t.i32("max")?,
            start: t.i32("start")?,
        },
    };
    Ok(ScalarVariable {
        name,
        value_reference: n.required_u32("valueReference")?,
        description: n.string("description"),
        causality: n.keyword("causality", "causality")?.unwrap_or_default(),
        variability: n.keyword("variability", "variability")?.unwrap_or_default(),
        initial: n.keyword("initial", "initial")?,
        value,
    })
}

fn model_structure(n: &Node<'_, '_>) -> Result<ModelStructure, ParseError> {
    n.at_most_once(&["Outputs", "Derivatives", "InitialUnknowns"])?;
    Ok(ModelStructure {
        outputs: list_of(n, "Outputs", "Unknown", unknown)?,
        derivatives: list_of(n, "Derivatives", "Unknown", unknown)?,
        initial_unknowns: list_of(n, "InitialUnknowns", "Unknown", unknown)?,
    })
}

fn unknown(n: &Node<'_, '_>) -> Result<Unknown, ParseError> {
    Ok(Unknown {
        index: n.required_u32("index")?,
        dependencies: n.list("dependencies", "list of xs:unsignedInt")?,
        dependencies_kind: n.list("dependenciesKind", "list of dependency kinds")?,
    })
}
