//! One walk over the elements of an XML document, each with its parent's name and its
//! attributes in document order: how every reader of this crate (and the command line's FMI
//! 3.0 importer) reads a model description.

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// Calls `visit(parent, name, attributes)` for every element in document order; `parent` is
/// "" for the root. Stops at the first error, of the XML or of `visit`.
pub fn for_each_element(
    xml: &str,
    mut visit: impl FnMut(&str, &str, &[(String, String)]) -> Result<(), String>,
) -> Result<(), String> {
    let mut reader = Reader::from_str(xml);
    let mut open: Vec<String> = Vec::new();
    loop {
        let event = reader.read_event().map_err(|e| format!("XML error: {e}"))?;
        let (element, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                open.pop();
                continue;
            }
            Event::Eof => return Ok(()),
            _ => continue,
        };
        let name = element.name().as_ref().to_string();
        let parent = open.last().map_or("", String::as_str);
        visit(parent, &name, &attributes(element)?)?;
        if !empty {
            open.push(name);
        }
    }
}

/// An element's attributes with their values normalized (entities and white space, XML 1.0).
fn attributes(element: &BytesStart) -> Result<Vec<(String, String)>, String> {
    element
        .attributes()
        .map(|a| {
            let a = a.map_err(|e| format!("malformed attribute: {e}"))?;
            let value = a
                .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .map_err(|e| format!("bad attribute value: {e}"))?;
            Ok((a.key.as_ref().to_string(), value.into_owned()))
        })
        .collect()
}
