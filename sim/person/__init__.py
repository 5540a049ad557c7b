"""A person in the loop: the real-time guard loop, the terminal and the web page, and their options."""
