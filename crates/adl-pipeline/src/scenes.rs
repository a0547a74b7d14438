//! Loading the block-insertion scenes (`scenes/*.toml`) from disk. Placeholder.
