//! Errors of the URDF crate: every one names the file, and where it can the line, column and
//! the URDF element (`joint `j2``, `link `hand``) at fault.

use rst_core::source::{Position, SourceError};
use rst_kinematics::KinematicsError;

/// `file:line:col` or `file` when the position is unknown.
fn at(file: &str, pos: &Option<Position>) -> String {
    match pos {
        Some(p) => format!("{file}:{p}"),
        None => file.to_string(),
    }
}

fn list(xs: &[String]) -> String {
    xs.iter()
        .map(|x| format!("`{x}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What can go wrong importing a URDF or loading a URDF option file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum UrdfError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// The file.
        file: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not well-formed XML.
    #[error("{}: malformed XML: {message}", at(file, pos))]
    Xml {
        /// The file.
        file: String,
        /// Where the XML parser stopped.
        pos: Option<Position>,
        /// The XML parser's message.
        message: String,
    },
    /// Well-formed XML that is not valid URDF: a missing or malformed attribute or element,
    /// a duplicate name, an unknown joint type.
    #[error("{}: {element}: {message}", at(file, pos))]
    Invalid {
        /// The file.
        file: String,
        /// Where the element starts, when known.
        pos: Option<Position>,
        /// The element, e.g. ``joint `j2` `` or `<robot>`.
        element: String,
        /// What is wrong, lowercase.
        message: String,
    },
    /// A joint of the chain whose type rst cannot model (prismatic, floating, planar,
    /// spherical).
    #[error(
        "{}: joint `{joint}`: a {kind} joint is in the chain to tip link `{tip}`; rst arms have revolute and continuous joints only (choose a tip link before it, or make it fixed)",
        at(file, pos)
    )]
    UnsupportedJoint {
        /// The file.
        file: String,
        /// Where the joint element starts.
        pos: Option<Position>,
        /// The joint's name.
        joint: String,
        /// Its URDF type.
        kind: String,
        /// Tip link of the chain.
        tip: String,
    },
    /// A joint of the chain that mimics another joint.
    #[error(
        "{}: joint `{joint}`: mimics joint `{mimicked}`; mimic joints cannot be modelled (every rst joint is commanded independently)",
        at(file, pos)
    )]
    Mimic {
        /// The file.
        file: String,
        /// Where the `<mimic>` element starts.
        pos: Option<Position>,
        /// The mimic joint.
        joint: String,
        /// The joint it follows.
        mimicked: String,
    },
    /// The chain from the base link branches and no tip link was chosen.
    #[error(
        "{}: link `{link}`: the chain branches here into joints {}; choose a tip link (option `tip_link`)",
        at(file, pos), list(children)
    )]
    Branch {
        /// The file.
        file: String,
        /// Where the link element starts.
        pos: Option<Position>,
        /// The link with more than one child joint.
        link: String,
        /// Its child joints.
        children: Vec<String>,
    },
    /// A joint names a parent or child link that the file does not define.
    #[error(
        "{}: joint `{joint}`: its {role} link `{link}` is not defined",
        at(file, pos)
    )]
    MissingLink {
        /// The file.
        file: String,
        /// Where the joint element starts.
        pos: Option<Position>,
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The undefined link.
        link: String,
    },
    /// An option names a link that the file does not define.
    #[error(
        "{file}: option `{option}`: no link `{link}` in the URDF (its links: {})",
        list(known)
    )]
    NoSuchLink {
        /// The file.
        file: String,
        /// `base_link` or `tip_link`.
        option: &'static str,
        /// The name given.
        link: String,
        /// The links the file defines.
        known: Vec<String>,
    },
    /// The tip link is not a descendant of the base link.
    #[error("{file}: tip link `{tip}` is not below base link `{base}` (its root is `{root}`)")]
    NotBelow {
        /// The file.
        file: String,
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
        /// The root reached walking up from the tip.
        root: String,
    },
    /// A link is the child of two joints, or the joints form a cycle: the file is not a tree.
    #[error("{}: link `{link}`: {message}", at(file, pos))]
    NotATree {
        /// The file.
        file: String,
        /// Where the link element starts.
        pos: Option<Position>,
        /// The link.
        link: String,
        /// What is wrong.
        message: String,
    },
    /// More than one root link and no base link chosen.
    #[error("{file}: the URDF has {} root links ({}); choose a base link (option `base_link`)", roots.len(), list(roots))]
    MultipleRoots {
        /// The file.
        file: String,
        /// The links that are no joint's child.
        roots: Vec<String>,
    },
    /// The chain between base and tip has no revolute or continuous joint.
    #[error("{file}: no revolute or continuous joint between `{base}` and `{tip}`")]
    NoJoints {
        /// The file.
        file: String,
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// A joint of the chain whose axis, limits or velocity rst cannot use.
    #[error("{}: joint `{joint}`: {message}", at(file, pos))]
    Joint {
        /// The file.
        file: String,
        /// Where the joint element (or its `<limit>`/`<axis>`) starts.
        pos: Option<Position>,
        /// The joint.
        joint: String,
        /// What is wrong, lowercase.
        message: String,
    },
    /// An import option that cannot be used (e.g. `centers_deg` of the wrong length).
    #[error("option `{field}`: {message}")]
    Option {
        /// The option.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A syntax, schema or value error in a RON option file.
    #[error(transparent)]
    Source(Box<SourceError>),
    /// A RON arm model that did not load, or a spec that rst-kinematics rejected.
    #[error(transparent)]
    Model(#[from] KinematicsError),
}

impl UrdfError {
    /// The import option ([`UrdfOptions`](crate::UrdfOptions) field) this error is about, when
    /// it is about one: `base_link` or `tip_link` for a link that does not exist or does not
    /// make a chain, the option's name for an unusable option. A caller that took the options
    /// from a file (a scenario's `urdf` field) points its error at that field.
    pub fn option(&self) -> Option<&str> {
        match self {
            UrdfError::NoSuchLink { option, .. } => Some(*option),
            UrdfError::NotBelow { .. } | UrdfError::Branch { .. } => Some("tip_link"),
            UrdfError::MultipleRoots { .. } => Some("base_link"),
            UrdfError::Option { field, .. } => Some(field.as_str()),
            _ => None,
        }
    }
}
