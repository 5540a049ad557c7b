"""The security guard's web page: a local Starlette app (served by uvicorn) and its one HTML page."""
