"""Sweep tests share the repository root's fixtures; nothing of their own is needed here."""
