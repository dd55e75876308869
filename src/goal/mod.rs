//! Goal representations as composable feature blocks.
