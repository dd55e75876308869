//! Behaviour-cloning datasets: polars schema and parquet I/O.
