//! rocktrack-synth: Procedural planetary rover camera sequences with ground truth: LAB, PANGU and SEEKER analogues and pans over real images. (Work in progress.)
