"""Robot models, scenarios and the book chapters' QP builders."""
