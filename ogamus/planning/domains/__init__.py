"""Shipped PDDL domains (package data): ``on``, ``open_close``, ``objnav``. Load with ``load_domain(name)``."""
