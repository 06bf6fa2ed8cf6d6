"""The equations of the paper, one place each (no parallel plumbing here)."""
