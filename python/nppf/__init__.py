from nppf._native import __version__
