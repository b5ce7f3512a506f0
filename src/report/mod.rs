//! What a study leaves behind: the summary table (MODEL.md section 8) and its console form.

pub mod output;
pub mod summary;
pub mod table;
