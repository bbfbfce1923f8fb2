//! rocktrack-saliency: Itti-Koch-Niebur saliency with every ambiguity a typed option, and Otsu ROI extraction. (Work in progress.)
