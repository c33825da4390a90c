"""Blade structural models: rigid (rigid.py) and finite-element (elastic.py)."""
