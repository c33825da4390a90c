"""Blade-section aerodynamics (Xiong & Yu section 2.6)."""
