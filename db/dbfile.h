/**
 * @file dbfile.h
 * @brief Internal to db/: what a database path holds before SQLite opens it.
 */
#ifndef GP_DB_DBFILE_H
#define GP_DB_DBFILE_H

/** 1: starts with the SQLite header; 0: something else; -1: absent or empty. */
int gp_db_file_kind(const char *path);

#endif
