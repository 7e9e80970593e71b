"""What a chapter is: its record, its numeric claims over loops, its random instances."""
