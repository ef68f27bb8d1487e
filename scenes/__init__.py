"""Scenario files, installed as ``steprot.scenes`` (see ``steprot.resources``)."""
