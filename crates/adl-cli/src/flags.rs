//! Flag pieces several commands share: `--domain` ([`DomainArg`]) and the help text of a flag
//! whose default is defined elsewhere, once: a domain's ([`per_domain`], from the registry) or
//! one every domain shares ([`default_help`] and [`default_long_help`], from `adl-commands`).

use std::fmt::Display;

/// `--domain`: one of the registry's domains (`adl_commands::domains`), the default first.
#[derive(clap::Args, Clone, Debug)]
pub(crate) struct DomainArg {
    /// Task domain
    #[arg(
        id = "domain",
        long = "domain",
        default_value = adl_commands::domains::default_name(),
        value_parser = clap::builder::PossibleValuesParser::new(adl_commands::domains::names()),
        long_help = domain_help(),
    )]
    pub(crate) name: String,
}

/// The domains and what each is, for `--help`.
fn domain_help() -> String {
    let mut text = String::from("Task domain:");
    for d in adl_commands::domains::all() {
        text.push_str(&format!("\n  {}: {}", d.name, d.about));
    }
    text
}

/// `[default: <first domain's>; <other>: <its>]` for a flag whose default is the domain's.
pub(crate) fn per_domain(value: impl Fn(&adl_commands::domains::Defaults) -> String) -> String {
    adl_commands::domains::per_domain_default(value)
}

/// The `-h` help of an `Option` flag whose default (`default`) the library applies: `text`
/// and the default, as clap shows a default of its own.
pub(crate) fn default_help(text: &str, default: impl Display) -> String {
    format!("{text} [default: {default}]")
}

/// The `--help` help of such a flag: the default in a paragraph of its own, as clap shows one.
pub(crate) fn default_long_help(text: &str, default: impl Display) -> String {
    format!("{text}\n\n[default: {default}]")
}
