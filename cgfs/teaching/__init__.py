"""The teaching harness: exercises, checks and grading of students' submissions."""
