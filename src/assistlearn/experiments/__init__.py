"""The paper's experiments: personalization (Figures 8, 9), the whole study pipeline, the report."""
