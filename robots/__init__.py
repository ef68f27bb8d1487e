"""Robot models and profiles, installed as ``steprot.robots`` (see ``steprot.resources``)."""
