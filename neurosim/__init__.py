"""neurosim: modular neural networks as data, in the style of Promethe."""
__version__ = "0.1.0"
