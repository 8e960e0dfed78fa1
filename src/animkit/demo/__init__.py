"""The built-in demo character (made by code) and the study's comparisons run on it."""
