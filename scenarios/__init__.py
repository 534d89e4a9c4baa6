"""The scenario and vehicle files shipped with auvctl (data only; installed as ``auvctl.scenarios``).

This directory is the source of the files; pyproject.toml maps it to the package
``auvctl.scenarios`` so that a wheel and an editable install both carry them. This file exists
so that the package can be found by ``importlib`` in either kind of install.
"""
