"""The web app's tables: accounts, the audit log, label corrections, unusable marks (repository/site.py).

Revision 0002, after 0001.
"""

from alembic import op
import sqlalchemy as sa


revision = '0002'
down_revision = '0001'
branch_labels = None
depends_on = None


def upgrade() -> None:
    # Idempotent, as the baseline: Alembic runs every revision on a repository from before revisions.
    have = set(sa.inspect(op.get_bind()).get_table_names())
    if 'accounts' not in have:
        op.create_table('accounts',
        sa.Column('name', sa.String(length=255), nullable=False),
        sa.Column('role', sa.String(length=16), nullable=False),
        sa.Column('password_hash', sa.Text(), nullable=False),
        sa.Column('created', sa.DateTime(timezone=True), nullable=False),
        sa.CheckConstraint("role IN ('caregiver', 'admin')", name='ck_account_role'),
        sa.PrimaryKeyConstraint('name')
        )
    if 'audit' not in have:
        op.create_table('audit',
        sa.Column('id', sa.Integer(), nullable=False),
        sa.Column('at', sa.DateTime(timezone=True), nullable=False),
        sa.Column('who', sa.String(length=255), nullable=False),
        sa.Column('action', sa.String(length=64), nullable=False),
        sa.Column('target', sa.Text(), nullable=False),
        sa.Column('detail', sa.Text(), nullable=False),
        sa.PrimaryKeyConstraint('id')
        )
        with op.batch_alter_table('audit', schema=None) as batch_op:
            batch_op.create_index(batch_op.f('ix_audit_at'), ['at'], unique=False)
    if 'label_corrections' not in have:
        op.create_table('label_corrections',
        sa.Column('id', sa.Integer(), nullable=False),
        sa.Column('demonstration_pk', sa.Integer(), nullable=False),
        sa.Column('at', sa.DateTime(timezone=True), nullable=False),
        sa.Column('who', sa.String(length=255), nullable=False),
        sa.Column('speech_before', sa.String(length=32), nullable=True),
        sa.Column('movement_before', sa.String(length=32), nullable=True),
        sa.Column('speech', sa.String(length=32), nullable=True),
        sa.Column('movement', sa.String(length=32), nullable=True),
        sa.ForeignKeyConstraint(['demonstration_pk'], ['demonstrations.pk'], ),
        sa.PrimaryKeyConstraint('id')
        )
        with op.batch_alter_table('label_corrections', schema=None) as batch_op:
            batch_op.create_index(batch_op.f('ix_label_corrections_demonstration_pk'), ['demonstration_pk'], unique=False)
    if 'unusable_marks' not in have:
        op.create_table('unusable_marks',
        sa.Column('id', sa.Integer(), nullable=False),
        sa.Column('demonstration_pk', sa.Integer(), nullable=False),
        sa.Column('at', sa.DateTime(timezone=True), nullable=False),
        sa.Column('who', sa.String(length=255), nullable=False),
        sa.Column('reason', sa.Text(), nullable=False),
        sa.Column('usable_before', sa.Boolean(), nullable=False),
        sa.Column('reason_before', sa.Text(), nullable=True),
        sa.ForeignKeyConstraint(['demonstration_pk'], ['demonstrations.pk'], ),
        sa.PrimaryKeyConstraint('id')
        )
        with op.batch_alter_table('unusable_marks', schema=None) as batch_op:
            batch_op.create_index(batch_op.f('ix_unusable_marks_demonstration_pk'), ['demonstration_pk'], unique=False)


def downgrade() -> None:
    with op.batch_alter_table('unusable_marks', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_unusable_marks_demonstration_pk'))

    op.drop_table('unusable_marks')
    with op.batch_alter_table('label_corrections', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_label_corrections_demonstration_pk'))

    op.drop_table('label_corrections')
    with op.batch_alter_table('audit', schema=None) as batch_op:
        batch_op.drop_index(batch_op.f('ix_audit_at'))

    op.drop_table('audit')
    op.drop_table('accounts')
