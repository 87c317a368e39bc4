"""naodyn's generated URDF models, shipped as package data (``naodyn.urdf``); written by ``naodyn.models.urdfgen``."""
