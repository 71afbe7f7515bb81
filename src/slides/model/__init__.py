"""Pydantic models of what a user writes."""
