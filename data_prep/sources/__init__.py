"""Sources of raw categories: anny (default, from PyPI), faust (SIG17 layout), generic (folder)."""
