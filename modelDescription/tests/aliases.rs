//! Alias sets (variables sharing a value reference and a base type): each rule of FMI 2.0 §2.2.7
//! fires and names both variables, a newcomer is checked against every earlier member (not just
//! the first), and a large set costs linear time with a bounded number of messages.

use std::time::{Duration, Instant};

use model_description::*;

/// A description with `variables` (one `<ScalarVariable>` per line from line 5) and no outputs
/// other than those listed in `outputs` (1-based indices).
fn description(variables: &[String], outputs: &[usize]) -> String {
    let outputs: String = outputs
        .iter()
        .map(|i| format!("<Unknown index=\"{i}\"/>"))
        .collect();
    let structure = if outputs.is_empty() {
        "<ModelStructure/>".to_owned()
    } else {
        format!("<ModelStructure><Outputs>{outputs}</Outputs></ModelStructure>")
    };
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <fmiModelDescription fmiVersion=\"2.0\" modelName=\"a\" guid=\"{{a}}\">\n\
         <CoSimulation modelIdentifier=\"a\"/>\n\
         <ModelVariables>\n{}\n</ModelVariables>\n{structure}\n</fmiModelDescription>\n",
        variables.join("\n")
    )
}

/// `<ScalarVariable>` on value reference 0 with these attributes and `<Real .../>` content.
fn real(name: &str, attributes: &str, real: &str) -> String {
    format!(
        "<ScalarVariable name=\"{name}\" valueReference=\"0\" {attributes}><Real {real}/></ScalarVariable>"
    )
}

fn local(name: &str) -> String {
    real(name, "causality=\"local\" variability=\"continuous\"", "")
}

fn constant(name: &str, start: f64) -> String {
    real(
        name,
        "causality=\"local\" variability=\"constant\"",
        &format!("start=\"{start}\""),
    )
}

/// The error-severity alias problems of a refused description, with their lines.
#[track_caller]
fn alias_errors(xml: &str) -> Vec<LocatedProblem> {
    match ModelDescription::from_xml_checked(xml) {
        Ok(_) => panic!("accepted:\n{xml}"),
        Err(ParseError {
            kind: ParseErrorKind::Invalid(problems),
            ..
        }) => problems
            .into_iter()
            .filter(|p| p.problem.message.contains("is also used by"))
            .collect(),
        Err(other) => panic!("refused for another reason: {other}"),
    }
}

/// Asserts that exactly one alias error is reported, at `line`, for `name` against `other`,
/// breaking the rule whose text contains `rule`.
#[track_caller]
fn assert_one(xml: &str, line: usize, name: &str, other: &str, rule: &str) {
    let errors = alias_errors(xml);
    assert_eq!(errors.len(), 1, "{errors:#?}");
    let e = &errors[0];
    assert_eq!(e.line, line, "{e:?}");
    assert_eq!(e.problem.location, name, "{e:?}");
    assert_eq!(e.problem.severity, Severity::Error);
    assert_eq!(e.problem.rule, "FMI 2.0 §2.2.7");
    assert!(
        e.problem
            .message
            .starts_with(&format!("valueReference 0 is also used by {other}: "))
            && e.problem.message.contains(rule),
        "{e:?}"
    );
}

#[test]
fn an_input_must_not_alias_an_output_even_behind_other_members() {
    // The output comes second, so comparing with the first member only would miss it.
    let xml = description(
        &[
            local("a"),
            real("y", "causality=\"output\" variability=\"continuous\"", ""),
            real(
                "u",
                "causality=\"input\" variability=\"continuous\"",
                "start=\"0\"",
            ),
        ],
        &[2],
    );
    assert_one(&xml, 7, "u", "y", "an input must not alias an output");
}

#[test]
fn two_settables_cannot_alias() {
    let xml = description(
        &[
            local("a"),
            real(
                "k",
                "causality=\"parameter\" variability=\"fixed\"",
                "start=\"1\"",
            ),
            real(
                "u",
                "causality=\"input\" variability=\"continuous\"",
                "start=\"1\"",
            ),
        ],
        &[],
    );
    assert_one(&xml, 7, "u", "k", "both can be set with fmi2Set*");
}

#[test]
fn a_constant_aliases_only_constants() {
    let xml = description(&[local("a"), constant("c", 1.0)], &[]);
    assert_one(
        &xml,
        6,
        "c",
        "a",
        "a constant can only alias another constant",
    );
    // And the other way round: a non-constant joining constants.
    let xml = description(&[constant("c", 1.0), constant("d", 1.0), local("a")], &[]);
    assert_one(
        &xml,
        7,
        "a",
        "c",
        "a constant can only alias another constant",
    );
}

#[test]
fn aliased_constants_need_one_start_value() {
    // The newcomer differs from the first constant.
    let xml = description(&[constant("c", 1.0), constant("d", 2.0)], &[]);
    assert_one(
        &xml,
        6,
        "d",
        "c",
        "aliased constants must have the same start value",
    );
    // The newcomer has the first constant's start but not that of a later one: both d and e are
    // reported, e against d.
    let xml = description(
        &[constant("c", 1.0), constant("d", 2.0), constant("e", 1.0)],
        &[],
    );
    let errors = alias_errors(&xml);
    let found: Vec<(usize, &str, &str)> = errors
        .iter()
        .map(|e| {
            let other = e
                .problem
                .message
                .trim_start_matches("valueReference 0 is also used by ")
                .split(':')
                .next()
                .unwrap_or_default();
            (e.line, e.problem.location.as_str(), other)
        })
        .collect();
    assert_eq!(found, vec![(6, "d", "c"), (7, "e", "d")], "{errors:#?}");
    // Equal constants are a harmless alias.
    let xml = description(
        &[constant("c", 1.0), constant("d", 1.0), constant("e", 1.0)],
        &[],
    );
    let md = ModelDescription::from_xml_checked(&xml).unwrap_or_else(|e| panic!("{e}"));
    let warnings: Vec<_> = md
        .validate()
        .into_iter()
        .filter(|p| p.message.contains("is also used by c (same base type)"))
        .collect();
    assert_eq!(warnings.len(), 2, "{warnings:#?}");
}

/// The start-value rule: two non-constants with start values, not both settable. In FMI 2.0
/// every start value of a non-constant makes it settable except under `initial="calculated"`,
/// where a start is forbidden, so the rule shows on a description whose second start breaks
/// that prohibition too.
#[test]
fn at_most_one_start_among_non_constants() {
    let xml = description(
        &[
            real(
                "x",
                "causality=\"local\" variability=\"continuous\" initial=\"approx\"",
                "start=\"1\"",
            ),
            local("a"),
            real(
                "y",
                "causality=\"local\" variability=\"continuous\" initial=\"calculated\"",
                "start=\"2\"",
            ),
        ],
        &[],
    );
    let md = ModelDescription::from_xml(&xml).unwrap();
    let problems = md.validate();
    assert!(
        problems.iter().any(|p| p.location == "y"
            && p.severity == Severity::Error
            && p.message
                == "valueReference 0 is also used by x: at most one non-constant variable of an \
                    alias set may have a start value"),
        "{problems:#?}"
    );
}

/// 20 000 variables on one value reference: linear time, and a bounded number of messages (the
/// pairwise check took 2.6 GB for 5 000 and exhausted memory for 20 000).
#[test]
fn a_large_alias_set_is_checked_in_linear_time_with_bounded_output() {
    const N: usize = 20_000;
    // Harmless: locals without start values. Accepted, with a bounded number of warnings.
    let harmless: Vec<String> = (0..N).map(|i| local(&format!("a{i}"))).collect();
    let xml = description(&harmless, &[]);
    let started = Instant::now();
    let md = ModelDescription::from_xml_checked(&xml).unwrap_or_else(|e| panic!("{e}"));
    let warnings: Vec<Problem> = md
        .validate()
        .into_iter()
        .filter(|p| p.message.contains("is also used by"))
        .collect();
    assert_eq!(warnings.len(), 6, "{} alias warnings", warnings.len());
    assert!(warnings.iter().all(|p| p.severity == Severity::Warning));
    assert!(
        warnings[0].location == "a1" && warnings[0].message.contains("also used by a0"),
        "{:?}",
        warnings[0]
    );
    let last = warnings.last().unwrap();
    assert!(
        last.message
            .contains(&format!("and {} more alias warnings", N - 1 - 6)),
        "{last:?}"
    );

    // Forbidden: all parameters with start values. Refused, with a bounded number of errors.
    let settable: Vec<String> = (0..N)
        .map(|i| {
            real(
                &format!("k{i}"),
                "causality=\"parameter\" variability=\"fixed\"",
                "start=\"1\"",
            )
        })
        .collect();
    let xml = description(&settable, &[]);
    let errors = alias_errors(&xml);
    assert_eq!(errors.len(), 6, "{} alias errors", errors.len());
    assert_eq!(errors[0].line, 6);
    assert!(
        errors
            .last()
            .unwrap()
            .problem
            .message
            .contains(&format!("and {} more alias errors", N - 1 - 6)),
        "{:?}",
        errors.last()
    );
    // The error's text shows them all, the count included.
    let text = ModelDescription::from_xml_checked(&xml)
        .unwrap_err()
        .to_string();
    assert!(
        text.contains(&format!("and {} more alias errors, not listed", N - 1 - 6))
            && !text.contains("; and "),
        "{text}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(20),
        "{:?}",
        started.elapsed()
    );
}
