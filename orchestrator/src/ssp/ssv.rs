//! `ssv:ParameterSet` (inline in an SSD or as a separate `.ssv` file) and value parsing shared
//! with the SSD reader.

use super::SspError;
use super::xml::Element;
use model_description::{BaseUnit, Unit};

use crate::spec::{Origin, ParameterSpec, Value};

/// One parameter as read: full variable name (prefix applied), value, unit, where it was given.
pub(crate) type Parameter = ParameterSpec;

/// Accepts the SSP versions this reader understands.
pub(crate) fn check_version(element: &Element, file: &str, what: &str) -> Result<(), SspError> {
    let version = element.required("version", file)?;
    match version.trim() {
        "1.0" | "2.0" => Ok(()),
        other => Err(SspError::at(
            file,
            element.line,
            format!("{what} version `{other}` is not supported (expected 1.0 or 2.0)"),
        )),
    }
}

/// Appends the parameters of the `ssv:ParameterSet` `set` (found in `file`) to `out`, each name
/// prefixed with `prefix`. A value's `unit` is looked up in the set's own `Units`, then in
/// `outer_units` (the SSD's, for a set inline in it).
pub(crate) fn read_parameter_set(
    set: &Element,
    file: &str,
    prefix: &str,
    outer_units: &[Unit],
    out: &mut Vec<Parameter>,
) -> Result<(), SspError> {
    if set.name != "ParameterSet" {
        return Err(SspError::at(
            file,
            set.line,
            format!("expected <ssv:ParameterSet>, found <{}>", set.name),
        ));
    }
    check_version(set, file, "parameter set")?;
    set.required("name", file)?;
    let parameters = set.child("Parameters").ok_or_else(|| {
        SspError::at(
            file,
            set.line,
            "<ssv:ParameterSet> lacks its <ssv:Parameters> element".to_owned(),
        )
    })?;
    let mut units = read_units(set, file)?;
    units.extend(outer_units.iter().cloned());
    let mut seen: Vec<(&str, usize)> = Vec::new();
    for parameter in parameters.children_named("Parameter") {
        let name = parameter.required("name", file)?;
        // Twice is a slip (the CLI refuses a second --param of a name), not an override: one of
        // the two values would be silently lost.
        if let Some((_, first)) = seen.iter().find(|(n, _)| *n == name) {
            return Err(SspError::at(
                file,
                parameter.line,
                format!("parameter `{name}` is given twice in this set (first at line {first})"),
            ));
        }
        seen.push((name, parameter.line));
        let (value, unit) = parameter_value(parameter, name, file)?;
        out.push(ParameterSpec {
            variable: format!("{prefix}{name}"),
            value,
            // A unit the file does not define is known by its name only; the builder accepts
            // it if it is the variable's own unit or one of its FMU's display units.
            unit: unit.map(|unit| {
                units
                    .iter()
                    .find(|u| u.name == unit)
                    .cloned()
                    .unwrap_or(Unit {
                        name: unit.to_owned(),
                        base_unit: None,
                        display_units: Vec::new(),
                    })
            }),
            origin: Origin {
                file: file.to_owned(),
                line: parameter.line,
            },
        });
    }
    Ok(())
}

/// The `<ssc:Unit>` definitions of `owner`'s `Units` child (an `ssv:ParameterSet` or the
/// `ssd:SystemStructureDescription`), each with its `<ssc:BaseUnit>` if it has one.
pub(crate) fn read_units(owner: &Element, file: &str) -> Result<Vec<Unit>, SspError> {
    let mut units = Vec::new();
    for unit in owner
        .children_named("Units")
        .flat_map(|u| u.children_named("Unit"))
    {
        let name = unit.required("name", file)?;
        let base_unit = match unit.child("BaseUnit") {
            None => None,
            Some(base) => {
                let exponent = |key: &str| match base.attr(key) {
                    None => Ok(0),
                    Some(text) => parse_integer(text, file, base.line),
                };
                let number = |key: &str, default: f64| match base.attr(key) {
                    None => Ok(default),
                    Some(text) => parse_real(text, file, base.line),
                };
                let mut exponents = [0; 8];
                for (value, name) in exponents.iter_mut().zip(BaseUnit::SI_NAMES) {
                    *value = exponent(name)?;
                }
                let base_unit = BaseUnit::from_exponents(
                    exponents,
                    number("factor", 1.0)?,
                    number("offset", 0.0)?,
                );
                if !(base_unit.factor.is_finite()
                    && base_unit.factor != 0.0
                    && base_unit.offset.is_finite())
                {
                    return Err(SspError::at(
                        file,
                        base.line,
                        format!(
                            "unit `{name}`: factor {} and offset {} must be finite and the \
                             factor non-zero",
                            base_unit.factor, base_unit.offset
                        ),
                    ));
                }
                Some(base_unit)
            }
        };
        if units.iter().any(|u: &Unit| u.name == name) {
            return Err(SspError::at(
                file,
                unit.line,
                format!("unit `{name}` is defined twice"),
            ));
        }
        units.push(Unit {
            name: name.to_owned(),
            base_unit,
            display_units: Vec::new(),
        });
    }
    Ok(units)
}

/// The value of one `ssv:Parameter` (its first child of a known type) and the unit a Real
/// value is given in.
fn parameter_value<'a>(
    parameter: &'a Element,
    name: &str,
    file: &str,
) -> Result<(Value, Option<&'a str>), SspError> {
    if let Some(dimension) = parameter.children.iter().find(|c| c.name == "Dimension") {
        return Err(SspError::at(
            file,
            dimension.line,
            format!(
                "parameter `{name}` is an array (SSP 2.0 <ssc:Dimension>); array parameters are \
                 not supported (give each element as a parameter of its own, `{name}[1]`, ...)"
            ),
        ));
    }
    const VALUE_KINDS: [&str; 15] = [
        "Real",
        "Float64",
        "Float32",
        "Integer",
        "Int8",
        "UInt8",
        "Int16",
        "UInt16",
        "Int32",
        "UInt32",
        "Int64",
        "UInt64",
        "Boolean",
        "String",
        "Enumeration",
    ];
    let mut values = parameter
        .children
        .iter()
        .filter(|c| VALUE_KINDS.contains(&c.name.as_str()));
    if let (Some(_), Some(second)) = (values.next(), values.next()) {
        return Err(SspError::at(
            file,
            second.line,
            format!(
                "parameter `{name}` has two values (<ssv:{}> is its second)",
                second.name
            ),
        ));
    }
    for typed in &parameter.children {
        let line = typed.line;
        let text = || typed.required("value", file);
        let unit = typed.attr("unit").map(str::trim).filter(|u| !u.is_empty());
        let value = match typed.name.as_str() {
            "Real" | "Float64" | "Float32" => Value::Real(parse_real(text()?, file, line)?),
            "Integer" | "Int8" | "UInt8" | "Int16" | "UInt16" | "Int32" | "UInt32" | "Int64"
            | "UInt64" => Value::Integer(parse_integer(text()?, file, line)?),
            "Boolean" => Value::Boolean(parse_boolean(text()?, file, line)?),
            "String" => Value::String(text()?.to_owned()),
            "Enumeration" => {
                // SSP gives the item's name; a number is taken too. The name is resolved against
                // the variable's enumeration type when the system is built (an unknown one is
                // refused there with the list of items).
                let item = text()?;
                match item.trim().parse::<i32>() {
                    Ok(number) => Value::Integer(number),
                    Err(_) => Value::String(item.trim().to_owned()),
                }
            }
            "Binary" => {
                return Err(SspError::at(
                    file,
                    line,
                    format!("parameter `{name}`: binary values are not supported"),
                ));
            }
            // Annotations and anything a later SSP version adds around the value.
            _ => continue,
        };
        let unit = if matches!(value, Value::Real(_)) {
            unit
        } else {
            None
        };
        return Ok((value, unit));
    }
    Err(SspError::at(
        file,
        parameter.line,
        format!(
            "parameter `{name}` has no value of a supported type \
             (ssv:Real, ssv:Integer, ssv:Boolean, ssv:String, ssv:Enumeration)"
        ),
    ))
}

/// Parses an `xs:double`, which spells the special values `INF`, `-INF` and `NaN`.
pub(crate) fn parse_real(text: &str, file: &str, line: usize) -> Result<f64, SspError> {
    let trimmed = text.trim();
    let special = match trimmed {
        "INF" | "+INF" => Some(f64::INFINITY),
        "-INF" => Some(f64::NEG_INFINITY),
        "NaN" => Some(f64::NAN),
        _ => None,
    };
    if let Some(value) = special {
        return Ok(value);
    }
    // Rust also accepts `inf`, `infinity` and `nan` in any case, which xs:double does not.
    let is_decimal = trimmed
        .bytes()
        .all(|b| b.is_ascii_digit() || matches!(b, b'+' | b'-' | b'.' | b'e' | b'E'));
    match trimmed.parse::<f64>() {
        Ok(value) if is_decimal => Ok(value),
        _ => Err(SspError::at(
            file,
            line,
            format!("`{text}` is not a real number"),
        )),
    }
}

/// Parses an integer that must fit FMI 2.0's 32-bit `fmi2Integer`.
fn parse_integer(text: &str, file: &str, line: usize) -> Result<i32, SspError> {
    let trimmed = text.trim();
    trimmed.parse::<i32>().map_err(|_| {
        let reason = if trimmed.parse::<i128>().is_ok() {
            "is out of the 32-bit range of FMI 2.0 integers"
        } else {
            "is not an integer"
        };
        SspError::at(file, line, format!("`{text}` {reason}"))
    })
}

/// Parses an `xs:boolean`.
fn parse_boolean(text: &str, file: &str, line: usize) -> Result<bool, SspError> {
    match text.trim() {
        "true" | "1" => Ok(true),
        "false" | "0" => Ok(false),
        _ => Err(SspError::at(
            file,
            line,
            format!("`{text}` is not a boolean (expected true, false, 1 or 0)"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::parse_real;

    #[test]
    fn reals_follow_xs_double() {
        assert_eq!(parse_real(" 1.5e-3 ", "f", 1), Ok(1.5e-3));
        assert_eq!(parse_real("-INF", "f", 1), Ok(f64::NEG_INFINITY));
        assert!(parse_real("NaN", "f", 1).is_ok_and(f64::is_nan));
        for bad in ["inf", "nan", "1,5", "", "0x10", "infinity"] {
            assert!(parse_real(bad, "f", 1).is_err(), "{bad:?} accepted");
        }
    }
}
