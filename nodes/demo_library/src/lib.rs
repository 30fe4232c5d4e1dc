//! The demonstration library: recording, durable storage (SQLite + MCAP), nearest-demo lookup, and the demo_library node.
