//! The results: table rows, their Markdown form and SVG charts.

mod markdown;
mod rows;
mod svg;

pub use markdown::*;
pub use rows::*;
pub use svg::*;
