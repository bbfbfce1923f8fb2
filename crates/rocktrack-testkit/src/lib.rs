//! rocktrack-testkit: Test helpers for rocktrack: ASCII-picture masks and planes, proptest strategies. (Work in progress.)
