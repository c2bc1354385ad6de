"""Cross-method properties: every exact method against Definition 2 of the paper."""
