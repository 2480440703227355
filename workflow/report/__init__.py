"""The validation report: metrics, figures, HTML."""
