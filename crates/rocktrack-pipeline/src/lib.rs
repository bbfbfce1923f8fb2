//! rocktrack-pipeline: Configuration types and stage composition for rocktrack's saliency and shape pipelines. (Work in progress.)
