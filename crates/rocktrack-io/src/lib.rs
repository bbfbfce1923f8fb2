//! rocktrack-io: Image, sequence and label-file IO for rocktrack: PNG/JPEG/PNM/TIFF decoding, MOTChallenge, COCO and YOLO labels, atomic writers. (Work in progress.)
