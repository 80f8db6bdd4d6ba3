//! Interaction regions: signed distance, nearest boundary point, outward normal.
