"""The window's tabs, one module each (Main, General, Orientation, Coffee, Help), their fields
declared as tables of :class:`rows.Row`."""
