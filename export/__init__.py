"""Writers that turn laminate geometry into files: DXF cut files, previews, sheets, manifest."""
