//! rocktrack-eval: Detection and tracking metrics: the paper's N-MODA and MOTA, CLEAR MOT, IDF1 and HOTA with py-motmetrics and TrackEval parity. (Work in progress.)
