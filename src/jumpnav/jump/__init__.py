"""Jump trajectory optimization through window-shaped obstacles (paper section IV)."""
