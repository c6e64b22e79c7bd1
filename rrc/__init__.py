"""rrc: reward-rational (implicit) choice (Jeon, Milli & Dragan, NeurIPS 2020)."""

__version__ = "0.1.0"
